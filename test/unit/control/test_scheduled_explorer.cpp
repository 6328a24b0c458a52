#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "control_test_support.hpp"
#include "ddc/control/coverage.hpp"
#include "ddc/control/random_explorer.hpp"
#include "ddc/control/scheduled_explorer.hpp"

namespace ddc::control {
namespace {

using test::error_message;
using test::kPeriodS;

constexpr double kBudgetS = 60.0;
constexpr double kRestS = 2.0;

TEST(TargetSchedule, IsContiguousFillsTheBudgetAndVisitsEveryLevel) {
  const TargetScheduleParams params;
  const std::vector<TargetSegment> schedule = make_target_schedule(params);
  ASSERT_FALSE(schedule.empty());
  EXPECT_EQ(schedule.front().start_s, 0.0);
  EXPECT_EQ(schedule.back().end_s, kBudgetS);
  for (std::size_t i = 0; i < schedule.size(); ++i) {
    EXPECT_LT(schedule[i].start_s, schedule[i].end_s) << i;
    if (i > 0) {
      EXPECT_EQ(schedule[i].start_s, schedule[i - 1].end_s) << i;
      EXPECT_NE(schedule[i].target_kmh, schedule[i - 1].target_kmh) << i;  // merged otherwise
    }
  }
  for (const double level : params.levels_kmh) {
    const bool visited = std::any_of(schedule.begin(), schedule.end(),
                                     [&](const TargetSegment& s) { return s.target_kmh == level; });
    EXPECT_TRUE(visited) << level;
  }
}

TEST(TargetSchedule, EveryEpisodeEndsAtRestSoTheNextStartsFromRest) {
  const std::vector<TargetSegment> schedule = make_target_schedule({});
  for (std::size_t i = 0; i + 1 < schedule.size(); ++i) {
    if (schedule[i].target_kmh > 0) {
      EXPECT_EQ(schedule[i + 1].target_kmh, 0.0) << i;
      // A rest alone, or merged with a following level 0, or cut by the budget.
      const double length = schedule[i + 1].end_s - schedule[i + 1].start_s;
      EXPECT_TRUE(length >= kRestS - 1e-9 || schedule[i + 1].end_s == kBudgetS) << i;
    }
  }
}

TEST(TargetSchedule, DwellTimesStayInTheirRangeAndTheSeedFixesTheSchedule) {
  TargetScheduleParams params;
  params.rest_s = 0;
  params.dwell_per_kmh_s = 0;
  params.levels_kmh = {1.0, 2.0, 3.0};
  params.budget_s = 1000;
  const std::vector<TargetSegment> a = make_target_schedule(params);
  for (std::size_t i = 0; i + 1 < a.size(); ++i) {  // the last one is cut by the budget
    const double dwell = a[i].end_s - a[i].start_s;
    EXPECT_GE(dwell, params.dwell_min_s);
    EXPECT_LE(dwell, params.dwell_max_s);
  }
  EXPECT_EQ(make_target_schedule(params), a);
  params.seed = 2;
  EXPECT_NE(make_target_schedule(params), a);
}

TEST(TargetSchedule, RejectsBadParameters) {
  TargetScheduleParams params;
  params.levels_kmh = {0.0, -1.0};
  EXPECT_EQ(error_message([&] { make_target_schedule(params); }),
            "schedule.levels_kmh[1] = -1: must be >= 0");
  params = {};
  params.dwell_max_s = 1;
  EXPECT_EQ(error_message([&] { make_target_schedule(params); }),
            "schedule.dwell_min_s = 4: must be <= schedule.dwell_max_s (1)");
  params = {};
  params.levels_kmh.clear();
  EXPECT_EQ(error_message([&] { make_target_schedule(params); }),
            "schedule.levels_kmh is empty: needs >= 1 level");
}

// Without the release, the explorer is the paper's rule with the schedule's target: a
// RandomExplorer fed that target by hand gives the same commands bit for bit; ctx.target_kmh
// is ignored.
TEST(ScheduledExplorer, IsTheRandomRuleDrivenByTheSchedule) {
  ScheduledExplorerParams params;
  params.release_at_rest = false;
  params.level_start_deg_per_kmh = 0;
  ScheduledExplorer scheduled(params);
  RandomExplorer reference;
  constexpr double kStartS = 100.0;  // the schedule clock starts at the first tick
  const std::array<double, 1> ignored = {99.0};
  double v = 0, last = 0;
  int targets_seen = 0;
  double previous_target = -1;
  for (int k = 0; k < 300; ++k) {
    ControlContext ctx;
    ctx.time_s = kStartS + kPeriodS * k;
    ctx.state.speed_kmh = v;
    ctx.target_kmh = ignored;
    ctx.last_command_deg = last;
    const double u = scheduled.step(ctx);
    const double target = scheduled.current_target_kmh();
    ASSERT_EQ(target, scheduled.target_at(kPeriodS * k)) << k;
    ControlContext by_hand = ctx;
    by_hand.target_kmh = std::span(&target, 1);
    ASSERT_EQ(u, reference.step(by_hand)) << k;
    if (target != previous_target) ++targets_seen;
    previous_target = target;
    last = u;
    v = std::max(0.0, 0.5 * (u - 12.0));  // a static stand-in plant, speed grows with u
  }
  EXPECT_GE(targets_seen, 8);  // 5 levels and their rests
}

TEST(ScheduledExplorer, StartsEachLevelFromItsGuessAndReleasesWhenARestBegins) {
  ScheduledExplorerParams params;
  params.level_start_deg_per_kmh = 0.5;
  params.random.step_min_deg = 1.0;  // fixed increments: every command is hand-computable
  params.random.step_max_deg = 1.0;
  params.random.initial_deg = 12.0;
  params.schedule.levels_kmh = {10.0};
  params.schedule.dwell_min_s = 2.0;
  params.schedule.dwell_max_s = 2.0;
  params.schedule.dwell_per_kmh_s = 0.0;
  params.schedule.rest_s = 1.0;
  ScheduledExplorer explorer(params);
  test::Ticker ticker(explorer);
  // 2 s = 10 ticks at 10 km/h from speed 0: from 12 + 0.5·10 = 17°, +1° each tick.
  for (int k = 1; k <= 10; ++k) EXPECT_EQ(ticker.step(0.0, 0.0), 17.0 + k);
  // Rest (target 0) at speed 5: back to 12°, then the rule's −1°.
  EXPECT_EQ(explorer.target_at(2.0), 0.0);
  EXPECT_EQ(ticker.step(5.0, 0.0), 11.0);
  EXPECT_EQ(ticker.step(5.0, 0.0), 10.0);  // only on entering the rest
}

TEST(ScheduledExplorer, ResetRestartsTheScheduleClockAndTheGenerator) {
  ScheduledExplorer explorer;
  const std::array<double, 1> target = {0.0};
  const auto run = [&](double start_s) {
    std::vector<double> out;
    for (int k = 0; k < 50; ++k) {
      ControlContext ctx;
      ctx.time_s = start_s + kPeriodS * k;
      ctx.state.speed_kmh = 3.0;
      ctx.target_kmh = target;
      out.push_back(explorer.step(ctx));
    }
    return out;
  };
  const std::vector<double> first = run(0.0);
  explorer.reset();
  EXPECT_EQ(run(500.0), first);
  EXPECT_EQ(explorer.target_at(1e9), explorer.schedule().back().target_kmh);
}

// First-order plant with pedal dead travel to 12°: 60 s of the plain rule at 10 km/h against
// 60 s of the scheduled rule. The schedule adds windows at standstill/creep and above 12 km/h
// (measured: 0–2 km/h 85 vs 22, 12–20 km/h 75 vs 18 windows).
TEST(ScheduledExplorer, CoversStandstillAndHighSpeedWhereThePlainRuleDoesNot) {
  const auto record = [](Controller& explorer) {
    std::vector<double> speeds, commands;
    const std::array<double, 1> target = {10.0};
    double v = 0;
    for (int k = 0; k < 300; ++k) {
      ControlContext ctx;
      ctx.time_s = kPeriodS * k;
      ctx.state.speed_kmh = v;
      ctx.target_kmh = target;
      const double u = explorer.step(ctx);
      speeds.push_back(v);
      commands.push_back(u);
      v += kPeriodS / 1.5 * (0.8 * std::max(0.0, u - 12.0) - v);
    }
    return coverage(speeds, commands);
  };
  RandomExplorer plain;
  ScheduledExplorer scheduled;
  const Coverage p = record(plain);
  const Coverage s = record(scheduled);
  ASSERT_EQ(p.windows, 270);
  ASSERT_EQ(s.windows, 270);
  const auto windows_in = [](const Coverage& c, double lo_kmh, double hi_kmh) {
    long n = 0;
    for (std::size_t i = 0; i < c.window_speed_kmh.counts.size(); ++i) {
      if (c.window_speed_kmh.edges[i] >= lo_kmh && c.window_speed_kmh.edges[i + 1] <= hi_kmh)
        n += c.window_speed_kmh.counts[i];
    }
    return n;
  };
  RecordProperty("plain_windows_below_2kmh", std::to_string(windows_in(p, 0, 2)));
  RecordProperty("scheduled_windows_below_2kmh", std::to_string(windows_in(s, 0, 2)));
  RecordProperty("plain_windows_above_12kmh", std::to_string(windows_in(p, 12, 20)));
  RecordProperty("scheduled_windows_above_12kmh", std::to_string(windows_in(s, 12, 20)));
  EXPECT_GT(windows_in(s, 0, 2), 2 * windows_in(p, 0, 2));
  EXPECT_GT(windows_in(s, 12, 20), windows_in(p, 12, 20) + 10);
}

}  // namespace
}  // namespace ddc::control
