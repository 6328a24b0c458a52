#pragma once
/// @file
/// The speed target of the controller node as a function of node time: a constant, a staircase
/// of steps, a linear ramp or a minimum-jerk stop (the `controller/target` profiles, DESIGN §4).
/// Evaluated at every control tick and, for DDC, over the horizon (t+1 … t+N).

#include <cstdint>
#include <span>
#include <vector>

namespace ddc::controller {

/// A target speed profile [km/h] over node time [s]. Immutable and always valid once built
/// (the factories validate and throw control::ControlError naming the profile and the value).
/// Every profile is defined for all times: before its start it holds its starting value, after
/// its end its final value.
class TargetProfile {
 public:
  enum class Kind : std::uint8_t {
    kConstant = 0,     ///< values = [speed_kmh]
    kSteps = 1,        ///< values = [t0_s, speed0_kmh, t1_s, speed1_kmh, …]
    kRamp = 2,         ///< values = [from_kmh, to_kmh, duration_s]
    kMinJerkStop = 3,  ///< values = [duration_s], from the target in force at the start to 0
  };

  /// A constant @p speed_kmh. @throws control::ControlError unless 0 <= speed <= max_kmh.
  static TargetProfile constant(double speed_kmh, double max_kmh);

  /// The profile of a `controller/target` message (ControllerTarget profile id and values; the
  /// ids equal Kind's values). @p start_s is the message stamp in node time [s]: the times of
  /// STEPS and RAMP/MIN_JERK_STOP durations count from it. @p current_kmh is the target in force
  /// at @p start_s, the start of a minimum-jerk stop and the value of a STEPS profile before t0.
  /// Rules (ControlError otherwise, naming the index and value): every value finite; speeds in
  /// [0, max_kmh]; STEPS: an even, non-zero count, t_i >= 0 and strictly increasing; RAMP: 3
  /// values, duration >= 0 (0 = a step at start_s); MIN_JERK_STOP: 1 value, duration > 0.
  static TargetProfile from_message(std::uint8_t profile, std::span<const double> values,
                                    double start_s, double current_kmh, double max_kmh);

  /// The target at node time @p time_s [km/h].
  double at(double time_s) const;

  /// out[k] = at(first_s + k · step_s) for k = 0 … out.size() − 1.
  void sample(double first_s, double step_s, std::span<double> out) const;

  Kind kind() const { return kind_; }
  /// The time the profile's times count from [s].
  double start_s() const { return start_s_; }

 private:
  TargetProfile(Kind kind, std::vector<double> values, double start_s, double initial_kmh)
      : kind_(kind), values_(std::move(values)), start_s_(start_s), initial_kmh_(initial_kmh) {}

  Kind kind_;
  std::vector<double> values_;  // as in the message
  double start_s_;
  double initial_kmh_;  // STEPS before t0; MIN_JERK_STOP's start speed
};

/// The minimum-jerk position blend s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ for τ clamped to [0, 1]: 0 → 1 with
/// zero first and second derivative at both ends, monotone in between.
double min_jerk_blend(double tau);

}  // namespace ddc::controller
