#pragma once
/// @file
/// Acceleration and ankle velocity as differences at the control rate — exactly the
/// acceleration_mps2 and joint_velocity_dps columns of the stream CSV (contracts.md).

#include <optional>

#include "ddc/control/controller.hpp"

namespace ddc::control {

/// Turns the sampled speed and ankle angle into a ControlState, one call per control tick.
class StateEstimator {
 public:
  /// @param speed_kmh  measured car velocity at this tick [km/h]
  /// @param ankle_deg  measured ankle pitch at this tick [deg]
  /// @param dt_s       time since the previous tick [s]; must be > 0
  /// @return accel_mps2 = Δv / dt / 3.6 and ankle_vel_dps = Δθ / dt; both 0 on the first call
  ///         and on the first call after reset().
  /// @throws ControlError if dt_s <= 0 or any input is not finite (state is left unchanged).
  ControlState update(double speed_kmh, double ankle_deg, double dt_s);

  /// The next update() is a first tick again.
  void reset();

 private:
  struct Sample {
    double speed_kmh;
    double ankle_deg;
  };
  std::optional<Sample> previous_;
};

}  // namespace ddc::control
