#pragma once
/// @file
/// musashi/muscle_state → musashi/joint_state: the encoder angle, its filtered derivative, and
/// the angle the body image (the joint-to-muscle table) assigns to the measured winch lengths.
/// No DDS, no wall clock.

#include <chrono>
#include <optional>
#include <span>

#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"

namespace ddc::muscle {

struct JointEstimate {
  double position_deg = 0;               ///< joint encoder
  double velocity_dps = 0;               ///< filtered d(encoder)/dt; 0 on the first sample
  double position_from_muscles_deg = 0;  ///< table inverse of the winch lengths (+ pretension)
};

class JointStateEstimator {
 public:
  /// @param velocity_filter_tau_s first-order low-pass time constant on the derivative [s];
  ///        0 = raw differences. @throws std::invalid_argument if negative or not finite.
  JointStateEstimator(MuscleCommandMapper mapper, double velocity_filter_tau_s);

  /// One muscle_state sample measured at @p stamp (ns, any monotonic clock).
  /// @param winch_lengths_m table order. @throws std::invalid_argument on a size mismatch.
  JointEstimate update(double encoder_deg, std::span<const double> winch_lengths_m, std::chrono::nanoseconds stamp);

  /// The next sample starts a new derivative (after a gap or on activate).
  void reset();

  const MuscleCommandMapper& mapper() const { return mapper_; }

 private:
  MuscleCommandMapper mapper_;
  double tau_s_;
  std::optional<std::chrono::nanoseconds> previous_stamp_;
  double previous_deg_ = 0;
  double velocity_dps_ = 0;
};

}  // namespace ddc::muscle
