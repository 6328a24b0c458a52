#pragma once
/// @file
/// Exploration that covers the operating range (DESIGN §5 "Beyond the paper"): the paper's
/// Random rule, driven not by one fixed target but by a seeded schedule of target levels —
/// standstill, low and high speeds, each episode starting from rest — within the same data
/// budget (60 s by default). The reference study found that the model of 60 s of the plain
/// rule is wrong near standstill (1 of 270 windows there); the schedule puts windows there.

#include <cstdint>
#include <string_view>
#include <vector>

#include "ddc/control/controller.hpp"
#include "ddc/control/random_explorer.hpp"

namespace ddc::control {

/// The target schedule. Names in messages carry the prefix "schedule.".
struct TargetScheduleParams {
  /// Target levels [km/h], each >= 0 (0 = standstill). Each round visits every level once,
  /// in a seeded random order.
  std::vector<double> levels_kmh = {0.0, 2.0, 5.0, 10.0, 15.0};
  /// Dwell time of each level: uniform in [dwell_min_s, dwell_max_s] plus dwell_per_kmh_s
  /// per km/h of the level [s], because the Random rule drifts only (step_min + step_max)/2
  /// per tick (0.5°, 2.5°/s) and needs longer to reach a high level. With the defaults one
  /// round takes 41–51 s, so 60 s visits every level at least once.
  double dwell_min_s = 4.0;
  double dwell_max_s = 6.0;
  double dwell_per_kmh_s = 0.4;
  /// After every non-zero level, target 0 for rest_s [s], so the next episode starts from
  /// rest (how fast the car stops is the plant's business); 0 = no rest segments.
  double rest_s = 2.0;
  /// Length of the schedule [s]: the data budget (300 samples at 5 Hz). The last segment is
  /// cut at the budget; after it the last target holds.
  double budget_s = 60.0;
  /// Seed of the level order and the dwell times (std::mt19937_64, fixed mapping to [0, 1)).
  std::uint64_t seed = 1;

  /// @throws ControlError naming the field and value, e.g. "schedule.levels_kmh[2] = -1: ...".
  void validate() const;
};

/// One constant-target piece of the schedule: target_kmh over [start_s, end_s).
struct TargetSegment {
  double start_s = 0;
  double end_s = 0;
  double target_kmh = 0;
  bool operator==(const TargetSegment&) const = default;
};

/// The segments, contiguous from 0 to budget_s. The same params give the same schedule.
std::vector<TargetSegment> make_target_schedule(const TargetScheduleParams& params);

struct ScheduledExplorerParams {
  RandomExplorerParams random;    ///< the paper's rule ("random." in messages)
  TargetScheduleParams schedule;  ///< its targets ("schedule." in messages)
  /// At the first tick of every rest segment (target 0 after a non-zero level) the command
  /// returns to random.initial_deg, as at the start of the run: the foot leaves the throttle
  /// instead of drifting down at 2.5°/s, so the car coasts to rest and the next episode
  /// starts like the first.
  bool release_at_rest = true;
  /// At the first tick of every non-zero level the command restarts from
  /// random.initial_deg + level_start_deg_per_kmh · level [deg per km/h] (clipped): a rough
  /// guess of the command that holds the level, from which the rule explores. Without it
  /// (0 = continue from the current command) the rule's 2.5°/s drift reaches few of the high
  /// levels in their dwell — the reference study's "scheduling adds mostly standstill and
  /// creep". 1.5 is below the reference plant's ≈2 (20–25° hold 5 km/h from contact at 12°),
  /// so the rule climbs the rest of the way rather than overshooting.
  double level_start_deg_per_kmh = 1.5;
  void validate() const;  ///< validates random, schedule and level_start_deg_per_kmh
};

/// Each tick: v* = the schedule's target at (ctx.time_s − time of the first tick since
/// reset); on entering a rest segment (release_at_rest) the rule's command restarts from
/// random.initial_deg, on entering a non-zero level from initial_deg + level_start_deg_per_kmh
/// · level; then the Random rule with that target (RandomExplorer: same increments from the
/// same seed, clipped to the same limits). With release_at_rest = false and
/// level_start_deg_per_kmh = 0 it is exactly the paper's rule following the schedule.
/// ctx.target_kmh is ignored: the schedule is the target. current_target_kmh() is what the
/// stream's target_kmh column should record for the tick.
class ScheduledExplorer final : public Controller {
 public:
  explicit ScheduledExplorer(const ScheduledExplorerParams& params = {});  ///< validates
  std::string_view name() const override { return "scheduled_random"; }
  /// Restarts the schedule clock at the next tick and the Random rule from its seed.
  void reset() override;
  double step(const ControlContext& ctx) override;

  /// Target the last step used [km/h] (the first segment's before any step).
  double current_target_kmh() const { return current_target_kmh_; }
  /// Target at `elapsed_s` since the first tick [km/h]; the last target after the budget.
  double target_at(double elapsed_s) const;
  const std::vector<TargetSegment>& schedule() const { return schedule_; }
  const ScheduledExplorerParams& params() const { return params_; }

 private:
  std::size_t segment_at(double elapsed_s) const;

  ScheduledExplorerParams params_;
  std::vector<TargetSegment> schedule_;
  RandomExplorer random_;
  std::size_t segment_ = 0;  // index of the segment of the last step
  bool started_ = false;
  double start_time_s_ = 0;
  double current_target_kmh_ = 0;
};

}  // namespace ddc::control
