#pragma once
/// @file
/// One closed-loop run — the single code path of exploration and evaluation alike: the plant
/// at its own rate (1 kHz), the controller at the control rate, the joint command turned into
/// muscle lengths by the joint-to-muscle table as the muscle_actuator_adapter does.

#include <functional>
#include <vector>

#include "ddc/control/controller.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/plant/plant.hpp"

namespace ddc::experiment {

/// What one run does.
struct EpisodeSpec {
  double duration_s = 40.0;        ///< run length [s]; a whole number of control periods
  double control_period_s = 0.2;   ///< t_interval [s]; a whole number of plant steps
  double target_kmh = 5.0;         ///< constant speed target [km/h]
  double plant_dt_s = 0.001;       ///< the plant's fixed step [s] (PlantParams::sim.dt)
};

/// Everything measured in a run. Times are since the start of the run [s].
struct Episode {
  /// One row per control tick: the state measured at the tick, the command sent after it.
  std::vector<ddcnet::StreamRow> rows;
  /// One sample per wheel-speed frame (50 Hz), plus one at t = 0: what the metrics and plots use.
  std::vector<double> frame_time_s;
  std::vector<double> frame_speed_kmh;    ///< wheel speed reported in the frame [km/h]
  std::vector<double> frame_ankle_deg;    ///< joint encoder at the frame [deg]
  std::vector<double> frame_command_deg;  ///< ankle command in force at the frame [deg]

  /// Commands of every tick, in order [deg].
  std::vector<double> commands_deg() const;
};

/// Called after each tick's controller.step() with the tick's stream row (e.g. to log what the
/// controller optimized).
using TickObserver = std::function<void(const ddcnet::StreamRow& row)>;

/// Runs @p controller against @p plant for spec.duration_s: every control period it reads
/// the plant's Sensors (latest wheel-speed frame, joint encoder), updates a StateEstimator,
/// calls controller.step(), maps the ankle command to winch lengths with @p mapper (table −
/// pretension, as the muscle_actuator_adapter does) and sends them; between ticks the plant
/// steps at its own dt. The controller is reset first; the run starts from the plant's
/// current state (a fresh plant: at rest, the foot on the pedal).
/// @throws std::invalid_argument if the periods are not whole multiples or the table's
///         muscles differ from the plant's; whatever the controller or plant throws.
Episode run_episode(plant::Plant& plant, control::Controller& controller,
                    const muscle::MuscleCommandMapper& mapper, const EpisodeSpec& spec,
                    const TickObserver& observer = {});

}  // namespace ddc::experiment
