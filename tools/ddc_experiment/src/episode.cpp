#include "ddc/experiment/episode.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ddc/control/state_estimator.hpp"

namespace ddc::experiment {
namespace {

/// round(numerator / denominator) if it is a positive whole number (to 1e-9), else throws.
long whole_ratio(double numerator, double denominator, const char* what) {
  const double ratio = numerator / denominator;
  const double rounded = std::round(ratio);
  if (!(rounded >= 1.0) || std::abs(ratio - rounded) > 1e-9 * rounded) {
    throw std::invalid_argument(std::string(what) + " = " + std::to_string(ratio) +
                                ": must be a positive whole number");
  }
  return static_cast<long>(rounded);
}

}  // namespace

std::vector<double> Episode::commands_deg() const {
  std::vector<double> commands;
  commands.reserve(rows.size());
  for (const ddcnet::StreamRow& row : rows) commands.push_back(row.command_deg);
  return commands;
}

Episode run_episode(plant::Plant& plant, control::Controller& controller,
                    const muscle::MuscleCommandMapper& mapper, const EpisodeSpec& spec,
                    const TickObserver& observer) {
  const auto names = mapper.table().muscle_names();
  bool same_muscles = names.size() == plant::kMuscleCount;
  for (std::size_t m = 0; same_muscles && m < names.size(); ++m) {
    same_muscles = names[m] == plant::kMuscleNames[m];
  }
  if (!same_muscles) {
    throw std::invalid_argument(
        "joint-muscle table muscles differ from the plant's (tibialis_anterior, soleus, "
        "gastrocnemius, in this order)");
  }
  const long steps_per_tick =
      whole_ratio(spec.control_period_s, spec.plant_dt_s, "control period / plant dt");
  const long ticks = whole_ratio(spec.duration_s, spec.control_period_s,
                                 "run length / control period");

  Episode episode;
  episode.rows.reserve(static_cast<std::size_t>(ticks));
  const std::size_t frames_hint = static_cast<std::size_t>(spec.duration_s * 60.0) + 1;
  episode.frame_time_s.reserve(frames_hint);
  episode.frame_speed_kmh.reserve(frames_hint);
  episode.frame_ankle_deg.reserve(frames_hint);
  episode.frame_command_deg.reserve(frames_hint);

  const double start_s = plant.time_s();
  const auto record_frame = [&](double command_deg) {
    const plant::Sensors& sensors = plant.sensors();
    episode.frame_time_s.push_back(plant.time_s() - start_s);
    episode.frame_speed_kmh.push_back(sensors.wheel_speed_kmh);
    episode.frame_ankle_deg.push_back(sensors.joint_encoder_deg);
    episode.frame_command_deg.push_back(command_deg);
  };

  controller.reset();
  control::StateEstimator estimator;
  const double target = spec.target_kmh;
  // Before the first command the foot rests where the plant started it: the encoder says where.
  double last_command_deg = plant.sensors().joint_encoder_deg;
  record_frame(last_command_deg);
  std::uint32_t last_seq = plant.sensors().speed_frame_seq;
  std::array<double, plant::kMuscleCount> lengths_m{};

  for (long k = 0; k < ticks; ++k) {
    // The tick's time from its index, not from summed plant steps, so rows sit exactly on
    // the 0.2 s grid the trainer expects.
    const double time_s = static_cast<double>(k) * spec.control_period_s;
    const plant::Sensors& sensors = plant.sensors();
    const control::ControlState state =
        estimator.update(sensors.wheel_speed_kmh, sensors.joint_encoder_deg, spec.control_period_s);

    control::ControlContext ctx;
    ctx.time_s = time_s;
    ctx.state = state;
    ctx.target_kmh = std::span<const double>(&target, 1);
    ctx.last_command_deg = last_command_deg;
    const double command_deg = controller.step(ctx);

    // The real adapter resends at 100 Hz, but its command only changes at control ticks, so
    // sending it once per tick is the same to the plant (which holds the last command).
    mapper.command_lengths_m(command_deg, lengths_m);
    plant.set_muscle_command(lengths_m);

    episode.rows.push_back(ddcnet::StreamRow{time_s, state.speed_kmh, state.accel_mps2,
                                             state.ankle_deg, state.ankle_vel_dps, command_deg,
                                             target});
    if (observer) observer(episode.rows.back());
    last_command_deg = command_deg;

    for (long i = 0; i < steps_per_tick; ++i) {
      plant.step();
      if (plant.sensors().speed_frame_seq != last_seq) {
        last_seq = plant.sensors().speed_frame_seq;
        record_frame(command_deg);
      }
    }
  }
  return episode;
}

}  // namespace ddc::experiment
