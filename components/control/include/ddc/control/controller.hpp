#pragma once
/// @file
/// The one controller interface shared by PID1, PID2, Random and DDC (one code path in the
/// controller node and in ddc_experiment), and the per-tick inputs it receives.

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ddc::control {

/// Bad parameter, bad input or bad metric data; the message names the field and the value,
/// e.g. "pid1.kp = -1: must be >= 0".
class ControlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The state measured at one control tick, as the stream CSV defines it (see StateEstimator).
struct ControlState {
  double speed_kmh = 0;      ///< car velocity [km/h]
  double accel_mps2 = 0;     ///< (v_k − v_{k−1}) / dt / 3.6 [m/s²]; 0 on the first tick
  double ankle_deg = 0;      ///< ankle pitch angle [deg]
  double ankle_vel_dps = 0;  ///< (θ_k − θ_{k−1}) / dt [deg/s]; 0 on the first tick
};

/// Everything a controller sees at one tick.
struct ControlContext {
  double time_s = 0;                   ///< node/sim time of this tick [s]; strictly increasing
  ControlState state;                  ///< measured at this tick
  std::span<const double> target_kmh;  ///< [k] = target at tick t+k+1 [km/h]; size >= 1
  double last_command_deg = 0;         ///< command sent at the previous tick [deg]
};

/// A velocity controller producing the ankle pitch target. Implementations keep their own
/// state (integrators, RNG, warm start) between steps; step() throws ControlError on
/// non-finite input, an empty target or a tick time that does not increase.
class Controller {
 public:
  virtual ~Controller() = default;
  /// Short mode name: "pid1", "pid2", "random", "ddc".
  virtual std::string_view name() const = 0;
  /// Forget integrators, filters, warm start and tick history; restart the RNG from its seed.
  virtual void reset() = 0;
  /// One control tick → ankle pitch target [deg], already within the controller's limits.
  virtual double step(const ControlContext& ctx) = 0;
};

}  // namespace ddc::control
