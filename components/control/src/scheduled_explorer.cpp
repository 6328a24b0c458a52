#include "ddc/control/scheduled_explorer.hpp"

#include <algorithm>
#include <random>
#include <string>

#include "checks.hpp"

namespace ddc::control {
namespace {

double uniform01(std::mt19937_64& rng) {
  constexpr double kTwoToMinus53 = 1.0 / 9007199254740992.0;
  return static_cast<double>(rng() >> 11) * kTwoToMinus53;
}

}  // namespace

void TargetScheduleParams::validate() const {
  if (levels_kmh.empty()) {
    throw ControlError("schedule.levels_kmh is empty: needs >= 1 level");
  }
  for (std::size_t i = 0; i < levels_kmh.size(); ++i) {
    detail::require_non_negative("schedule.levels_kmh[" + std::to_string(i) + "]", levels_kmh[i]);
  }
  detail::require_positive("schedule.dwell_min_s", dwell_min_s);
  detail::require_ordered("schedule.dwell_min_s", dwell_min_s, "schedule.dwell_max_s", dwell_max_s,
                          true);
  detail::require_non_negative("schedule.dwell_per_kmh_s", dwell_per_kmh_s);
  detail::require_non_negative("schedule.rest_s", rest_s);
  detail::require_positive("schedule.budget_s", budget_s);
}

std::vector<TargetSegment> make_target_schedule(const TargetScheduleParams& params) {
  params.validate();
  std::mt19937_64 rng(params.seed);
  std::vector<double> round = params.levels_kmh;
  std::vector<TargetSegment> segments;
  double t = 0;
  double last_level = -1;
  const auto add = [&](double duration_s, double target_kmh) {
    const double end = std::min(t + duration_s, params.budget_s);
    if (end > t) segments.push_back({t, end, target_kmh});
    t = end;
  };
  while (t < params.budget_s) {
    // Fisher–Yates with the fixed [0, 1) mapping, so the order is the same on every library.
    for (std::size_t i = round.size() - 1; i > 0; --i) {
      const auto j = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(i + 1));
      std::swap(round[i], round[std::min(j, i)]);
    }
    // A round must not start with the level the previous one ended on (one long dwell).
    if (round.size() > 1 && round.front() == last_level) std::swap(round[0], round[1]);
    for (const double level : round) {
      const double dwell_s = params.dwell_min_s +
                             (params.dwell_max_s - params.dwell_min_s) * uniform01(rng) +
                             params.dwell_per_kmh_s * level;
      add(dwell_s, level);
      if (level > 0 && params.rest_s > 0) add(params.rest_s, 0.0);
      last_level = level;
    }
  }
  // Merge neighbours with the same target (a rest followed by the level 0).
  std::vector<TargetSegment> merged;
  for (const TargetSegment& s : segments) {
    if (!merged.empty() && merged.back().target_kmh == s.target_kmh) {
      merged.back().end_s = s.end_s;
    } else {
      merged.push_back(s);
    }
  }
  return merged;
}

void ScheduledExplorerParams::validate() const {
  random.validate();
  schedule.validate();
  detail::require_non_negative("scheduled_random.level_start_deg_per_kmh", level_start_deg_per_kmh);
}

ScheduledExplorer::ScheduledExplorer(const ScheduledExplorerParams& params)
    : params_(params), schedule_(make_target_schedule(params.schedule)), random_(params.random) {
  params_.validate();
  reset();
}

void ScheduledExplorer::reset() {
  random_.reset();
  segment_ = 0;
  started_ = false;
  start_time_s_ = 0;
  current_target_kmh_ = schedule_.front().target_kmh;
}

std::size_t ScheduledExplorer::segment_at(double elapsed_s) const {
  const auto it =
      std::upper_bound(schedule_.begin(), schedule_.end(), elapsed_s,
                       [](double t, const TargetSegment& segment) { return t < segment.end_s; });
  return it == schedule_.end() ? schedule_.size() - 1
                               : static_cast<std::size_t>(it - schedule_.begin());
}

double ScheduledExplorer::target_at(double elapsed_s) const {
  return schedule_[segment_at(elapsed_s)].target_kmh;
}

double ScheduledExplorer::step(const ControlContext& ctx) {
  detail::check_context("scheduled_random", ctx);
  if (!started_) {
    started_ = true;
    start_time_s_ = ctx.time_s;
  }
  const double elapsed_s = ctx.time_s - start_time_s_;
  if (elapsed_s < 0) {
    detail::fail("scheduled_random: ctx.time_s", ctx.time_s,
                 "must not be before the first tick (" + detail::format_value(start_time_s_) + ")");
  }
  const std::size_t segment = segment_at(elapsed_s);
  const bool entering = segment != segment_ || elapsed_s == 0;
  const double level_kmh = schedule_[segment].target_kmh;
  if (entering && level_kmh > 0 && params_.level_start_deg_per_kmh > 0) {
    random_.restart_command(params_.random.initial_deg +
                            params_.level_start_deg_per_kmh * level_kmh);
  } else if (entering && level_kmh == 0 && params_.release_at_rest && segment > 0 &&
             schedule_[segment - 1].target_kmh > 0) {
    random_.restart_command(params_.random.initial_deg);  // a rest begins
  }
  segment_ = segment;
  current_target_kmh_ = schedule_[segment].target_kmh;
  ControlContext scheduled = ctx;
  scheduled.target_kmh = std::span(&current_target_kmh_, 1);
  return random_.step(scheduled);
}

}  // namespace ddc::control
