#pragma once
/// @file Acquisition that spends the data budget where the model is unsure (issue 12, item 3).
///
/// The budget's first part is the scheduled exploration (control::ScheduledExplorer). At the
/// switch, a model is fitted on the rows recorded so far (the caller's fit function: the same
/// training as the final one, an ensemble of at least two members). The rest of the budget is
/// spent in dwells of dwell_s, each at the candidate level where that ensemble disagrees most:
///
///   candidates  = for each task target v*: levels v* · (1 + f), f evenly spaced in
///                 [−neighborhood, +neighborhood] (levels_per_target of them, ≥ 0 km/h);
///   score(v)    = mean over probe sequences p of rms_k σ_k(v, p) / (1 + dwells already at v),
///                 σ_k = the members' spread of the k-th predicted speed, from the model's own
///                 steady state at v under its steady-state command c(v) (SteadyStateInverse),
///                 the horizon's commands c(v) + p, p a seeded random walk with the Random
///                 rule's increment size, clipped to the command limits;
///   dwell       = the Random rule (same increments and limits; its generator seeded with the
///                 rule's seed + 1) with target v, its command restarted at c(v): the data
///                 lands at the level.
///
/// The visit discount keeps one level from taking every dwell when the model is not refitted in
/// between. Only the levels near the task's targets are candidates: the budget goes where the
/// controller will need the model, not where the spread is largest anywhere.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::controller {

/// Names in messages carry the prefix "exploration.active." (ddc_experiment) — the controller
/// node's parameters use the same names under "explore.active.".
struct ActiveAcquisitionParams {
  bool enabled = false;
  /// Share of the budget spent actively, at its end (0 < · < 1). 1/3 of 60 s = 20 s: 4 dwells.
  double fraction = 1.0 / 3.0;
  /// The task's target speeds [km/h] (ddc_experiment: run.targets_kmh), each > 0.
  std::vector<double> targets_kmh = {5.0, 10.0};
  /// Candidate levels per target (≥ 1) within ± neighborhood (fraction of the target, [0, 1)).
  int levels_per_target = 5;
  double neighborhood = 0.2;
  /// Length of one dwell at a chosen level [s] (> 0).
  double dwell_s = 5.0;
  /// Probe command sequences per candidate (≥ 1).
  int probes = 16;
  /// Seed of the probe sequences (std::mt19937_64).
  std::uint64_t seed = 1;
  /// @throws control::ControlError "<prefix>.<name> = <value>: must be …".
  void validate(const std::string& prefix = "exploration.active") const;
};

/// One dwell of the active part: where it went and why.
struct ActiveDwell {
  double start_s = 0;     ///< elapsed time since the first tick [s]
  double level_kmh = 0;   ///< the chosen level
  double command_deg = 0; ///< c(level), where the Random rule restarted
  double score_kmh = 0;   ///< its discounted score
  double spread_kmh = 0;  ///< its undiscounted mean rms spread
};

/// Fits the model of the active part on the rows recorded so far.
using ActiveFit = std::function<ddcnet::Ensemble(const std::vector<ddcnet::StreamRow>& rows)>;

/// A control::Controller that explores: the scheduled explorer until the switch, then the
/// active dwells. ctx.target_kmh is ignored (the schedule or the chosen level is the target);
/// current_target_kmh() is what the stream's target column should record.
class ActiveExplorer final : public control::Controller {
 public:
  /// @p budget_s is the whole data budget [s] (the first part is budget_s · (1 − fraction));
  /// @p scheduled.schedule.budget_s is set to the first part. @p fit is called once, at the
  /// switch. Validates (throws control::ControlError).
  ActiveExplorer(control::ScheduledExplorerParams scheduled, const ActiveAcquisitionParams& active,
                 double budget_s, ActiveFit fit);
  /// With a model already at hand (the controller node: the one it has loaded): the active part
  /// uses it, and the first part is skipped when @p skip_first_part.
  ActiveExplorer(control::ScheduledExplorerParams scheduled, const ActiveAcquisitionParams& active,
                 double budget_s, const ddcnet::Ensemble& model, bool skip_first_part);

  std::string_view name() const override { return "active_random"; }
  void reset() override;
  double step(const control::ControlContext& ctx) override;

  double current_target_kmh() const { return current_target_kmh_; }
  /// Elapsed time [s] at which the active part starts.
  double switch_s() const { return switch_s_; }
  const std::vector<ActiveDwell>& dwells() const { return dwells_; }
  /// Every candidate level and its undiscounted score (after the switch; empty before).
  const std::vector<std::pair<double, double>>& candidate_spreads() const { return candidates_; }

  /// The mean rms spread of @p model's predictions at @p level_kmh (see the file comment).
  /// Exposed for tests and the report.
  static double level_spread(const ddcnet::Ensemble& model, double level_kmh, double command_deg,
                             const control::RandomExplorerParams& random, int probes, std::uint64_t seed);

 private:
  void start_active();
  void next_dwell(double elapsed_s);

  ActiveAcquisitionParams active_;  // first: validated before the rest is built from it
  control::ScheduledExplorerParams scheduled_params_;
  double switch_s_;
  ActiveFit fit_;
  std::optional<ddcnet::Ensemble> given_;
  control::ScheduledExplorer scheduled_;
  control::RandomExplorer random_;

  std::optional<ddcnet::Ensemble> model_;
  std::vector<ddcnet::StreamRow> rows_;  // the first part's, for the fit (released after it)
  std::vector<std::pair<double, double>> candidates_;  // level, spread
  std::vector<double> commands_;                       // c(level) per candidate
  std::vector<int> visits_;
  std::vector<ActiveDwell> dwells_;
  bool started_ = false;
  double start_time_s_ = 0;
  double dwell_end_s_ = 0;
  double current_target_kmh_ = 0;
};

}  // namespace ddc::controller
