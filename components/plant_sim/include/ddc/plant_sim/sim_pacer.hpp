#pragma once
/// @file
/// Real-time pacing of a fixed-step simulation, and the output schedule on the step grid.
/// No DDS, no clock reads: the wall time (any monotonic clock, ns) is passed in, so tests run
/// the pacer through any timeline they like.
///
/// The pacer never drifts and never skips: at wall time w after an anchor (w0, n0) the
/// simulation owes n0 + floor((w − w0) × factor / dt) steps in total. A machine that cannot keep
/// up falls behind (the backlog grows) and catches up when it can; no step is ever dropped.
/// limit_backlog() bounds how much it catches up: the rest of the delay is given up (the
/// simulation then ran slower than the factor for a while), so a stalled simulation does not
/// come back in a burst far faster than the factor that the processes on its clock cannot follow.

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string_view>

namespace ddc::plant_sim {

using Nanos = std::chrono::nanoseconds;

/// A pacing or schedule setting that cannot work (names the parameter and the value).
class SimConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Steps of @p dt_s per period of an output at @p rate_hz. The period must be a whole number
/// (≥ 1) of plant steps, so every output falls exactly on a step.
/// @throws SimConfigError naming @p parameter, the rate and dt otherwise (or for a rate or dt
///         that is not finite and positive).
std::uint64_t steps_per_period(double rate_hz, double dt_s, std::string_view parameter);

class SimPacer {
 public:
  /// @param dt_s plant step [s] (≥ 1 ns; paced as a whole number of ns);
  /// @param real_time_factor sim seconds per wall second (> 0).
  /// @throws SimConfigError for a non-finite or non-positive value.
  SimPacer(double dt_s, double real_time_factor);

  /// Anchors the schedule: at @p wall_now, @p steps_done steps have been run. Call when the
  /// simulation (re)starts; time spent stopped is not owed.
  void start(Nanos wall_now, std::uint64_t steps_done);

  /// Total number of steps that should have run by @p wall_now (≥ the anchor's steps_done).
  std::uint64_t target_steps(Nanos wall_now) const;
  /// Steps still owed at @p wall_now when @p steps_done have run (0 when on or ahead of time).
  std::uint64_t steps_owed(Nanos wall_now, std::uint64_t steps_done) const;
  /// The earliest wall time at which step number @p step (total count, > the anchor's) is due.
  Nanos due_time(std::uint64_t step) const;
  /// How far behind schedule the simulation is at @p wall_now, in wall seconds (0 when on time).
  double backlog_s(Nanos wall_now, std::uint64_t steps_done) const;
  /// When more than @p max_backlog_s (wall s, > 0) behind at @p wall_now, re-anchors so that
  /// exactly @p max_backlog_s is owed. @return the wall seconds given up (0 when within it).
  double limit_backlog(Nanos wall_now, std::uint64_t steps_done, double max_backlog_s);

  double dt_s() const { return dt_s_; }
  /// The step in whole nanoseconds: step n is at sim time n × dt_ns().
  std::int64_t dt_ns() const { return dt_ns_; }
  double real_time_factor() const { return factor_; }

 private:
  double dt_s_;
  double factor_;
  std::int64_t dt_ns_ = 0;  ///< dt in whole nanoseconds (the step grid the stamps use too)
  Nanos anchor_wall_{0};
  std::uint64_t anchor_steps_ = 0;
};

/// The achieved real-time factor between successive calls: Δsim / Δwall.
class RealTimeMeter {
 public:
  /// Starts a measurement window at (@p wall_now, @p sim_time_s).
  void reset(Nanos wall_now, double sim_time_s);
  /// The factor achieved since the previous reset()/measure() (0 if no wall time passed), and
  /// starts the next window.
  double measure(Nanos wall_now, double sim_time_s);

 private:
  Nanos wall_{0};
  double sim_s_ = 0;
};

}  // namespace ddc::plant_sim
