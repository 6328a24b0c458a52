#include "ddc/muscle_actuator_adapter/joint_state_estimator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ddc::muscle {

JointStateEstimator::JointStateEstimator(MuscleCommandMapper mapper, double velocity_filter_tau_s)
    : mapper_(std::move(mapper)), tau_s_(velocity_filter_tau_s) {
  if (!(tau_s_ >= 0) || !std::isfinite(tau_s_)) {
    throw std::invalid_argument("velocity filter tau " + std::to_string(tau_s_) + " s: must be finite and >= 0");
  }
}

void JointStateEstimator::reset() {
  previous_stamp_.reset();
  velocity_dps_ = 0;
}

JointEstimate JointStateEstimator::update(double encoder_deg, std::span<const double> winch_lengths_m,
                                          std::chrono::nanoseconds stamp) {
  JointEstimate e;
  e.position_from_muscles_deg = mapper_.angle_from_command_deg(winch_lengths_m);
  e.position_deg = encoder_deg;
  if (previous_stamp_) {
    const double dt_s = std::chrono::duration<double>(stamp - *previous_stamp_).count();
    if (dt_s > 0) {
      const double raw_dps = (encoder_deg - previous_deg_) / dt_s;
      velocity_dps_ += dt_s / (tau_s_ + dt_s) * (raw_dps - velocity_dps_);
    }
  }
  previous_stamp_ = stamp;
  previous_deg_ = encoder_deg;
  e.velocity_dps = velocity_dps_;
  return e;
}

}  // namespace ddc::muscle
