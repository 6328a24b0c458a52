#pragma once
/// @file
/// The muscle adapter's command path: joint target [deg] → winch lengths [m], shaped by the
/// joint range clamp, a joint-rate limit, a per-muscle tension limit and a command timeout.
/// No DDS, no wall clock: every time is passed in (node clock).

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"

namespace ddc::muscle {

using Nanos = std::chrono::nanoseconds;

/// An option out of range; the message names the option and the value.
class ShaperConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct ShaperOptions {
  /// Accepted joint range [deg]; commands outside are clamped. Must lie in the table's range.
  double joint_min_deg = -20.0;
  double joint_max_deg = 55.0;
  /// Joint-rate limit on the commanded angle [deg/s], > 0. Limiting the angle (not each
  /// length) keeps antagonist muscles consistent with one joint angle while they move.
  double max_rate_dps = 60.0;
  /// Per muscle [N], > 0: a muscle whose measured tension exceeds it is not shortened further.
  std::vector<double> tension_limit_n;
  /// A command older than this (stamp → now) is refused, and the last one expires after it:
  /// the output then holds where it is instead of moving on to an old target.
  Nanos command_timeout{std::chrono::milliseconds(500)};
  /// When set, an expired command makes this angle the target [deg] (within the joint range),
  /// reached at the rate limit, instead of holding: the deadman of a joint that presses a
  /// pedal, so a controller that dies mid-press does not leave it pressed. Unset = hold.
  std::optional<double> release_deg;
};

/// What set_command() did with a command.
struct CommandResult {
  enum class Verdict : std::uint8_t {
    kAccepted,  ///< within range, now the target
    kClamped,   ///< outside the joint range; the clamped angle is the target
    kStale,     ///< older than the timeout; ignored
  };
  Verdict verdict = Verdict::kAccepted;
  double target_deg = 0;  ///< the target now in force (unchanged when stale)
};

/// Turns sparse joint targets (5 Hz) into a smooth, limited stream of winch lengths (100 Hz).
class MuscleCommandShaper {
 public:
  /// @throws ShaperConfigError for a bad option (range outside the table, rate ≤ 0, wrong
  ///         number of tension limits, timeout ≤ 0).
  MuscleCommandShaper(MuscleCommandMapper mapper, ShaperOptions options);

  /// Forgets the command and the output (e.g. on activate).
  void reset();

  /// Where the joint is now [deg] (e.g. the encoder): the first output after reset() starts
  /// from here rather than jumping to the first command. Ignored once output has started.
  void seed(double joint_deg);

  /// A joint target stamped @p stamp, received at @p now.
  CommandResult set_command(double angle_deg, Nanos stamp, Nanos now);

  /// Advances the shaped output to @p now and writes the winch lengths [m] into @p lengths_m
  /// (muscle_count() values). @p tension_n: measured tensions in table order, or empty when
  /// none is known (then no tension limit applies). Returns false, writing nothing, until a
  /// command has been accepted. @throws std::invalid_argument on a size mismatch.
  bool update(Nanos now, std::span<const double> tension_n, std::span<double> lengths_m);

  std::size_t muscle_count() const { return mapper_.table().muscle_count(); }
  const MuscleCommandMapper& mapper() const { return mapper_; }
  const ShaperOptions& options() const { return options_; }
  /// The rate-limited joint angle of the last output [deg].
  double output_deg() const { return output_deg_; }
  /// The target in force [deg] (after clamping), if any.
  std::optional<double> target_deg() const { return target_deg_; }
  /// True when the last update found the command older than the timeout (output holding, or
  /// moving to ShaperOptions::release_deg).
  bool command_expired() const { return expired_; }
  /// True when the last update held muscle @p muscle (table order) against shortening because
  /// its tension exceeded the limit.
  bool tension_limited(std::size_t muscle) const { return tension_limited_.at(muscle); }
  /// Number of muscles the last update held against shortening.
  std::size_t tension_limited_count() const;

 private:
  MuscleCommandMapper mapper_;
  ShaperOptions options_;
  std::vector<double> max_slope_m_per_deg_;  // per muscle: steepest |dl/dθ| of the table

  std::optional<double> target_deg_;
  Nanos target_stamp_{0};
  std::optional<double> seed_deg_;
  bool started_ = false;
  Nanos last_update_{0};
  double output_deg_ = 0;
  bool expired_ = false;
  std::vector<double> desired_m_;  // scratch: lengths for output_deg_
  std::vector<double> output_m_;   // last lengths sent
  std::vector<bool> tension_limited_;
};

}  // namespace ddc::muscle
