#include "ddc/control/state_estimator.hpp"

#include "checks.hpp"

namespace ddc::control {

namespace {
constexpr double kKmhPerMps = 3.6;
}

ControlState StateEstimator::update(double speed_kmh, double ankle_deg, double dt_s) {
  detail::require_finite("StateEstimator: speed_kmh", speed_kmh);
  detail::require_finite("StateEstimator: ankle_deg", ankle_deg);
  detail::require_positive("StateEstimator: dt_s", dt_s);

  ControlState state;
  state.speed_kmh = speed_kmh;
  state.ankle_deg = ankle_deg;
  if (previous_) {
    state.accel_mps2 = (speed_kmh - previous_->speed_kmh) / dt_s / kKmhPerMps;
    state.ankle_vel_dps = (ankle_deg - previous_->ankle_deg) / dt_s;
  }
  previous_ = Sample{speed_kmh, ankle_deg};
  return state;
}

void StateEstimator::reset() { previous_.reset(); }

}  // namespace ddc::control
