// Issue 12 item 3: acquisition that spends the budget's last part where the ensemble disagrees.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/ddcnet/ensemble.hpp"

namespace {

using ddc::controller::ActiveAcquisitionParams;
using ddc::controller::ActiveExplorer;
namespace control = ddc::control;
namespace ddcnet = ddc::ddcnet;

constexpr int kHorizon = 10;
constexpr double kPeriod = 0.2;

// A one-layer network s_k = a · v_t + 0.4 · u_k: two members with different a disagree by
// |a1 − a2| · v / 2 (their standard deviation) at every step, so the spread grows with the level.
ddcnet::Model member(double a) {
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.hidden = {};
  ddcnet::LayerParams layer;
  layer.weight = Eigen::MatrixXd::Zero(shape.output_size(), shape.input_size());
  for (int k = 0; k < kHorizon; ++k) {
    layer.weight(k, 0) = a;
    layer.weight(k, shape.input_size() - kHorizon + k) = 0.4;
  }
  layer.bias = Eigen::VectorXd::Zero(shape.output_size());
  ddcnet::Standardization st;
  st.state_mean = Eigen::VectorXd::Zero(shape.state_dim);
  st.state_std = Eigen::VectorXd::Ones(shape.state_dim);
  return ddcnet::Model(shape, st, {layer});
}

ddcnet::Ensemble disagreeing_ensemble() { return ddcnet::Ensemble(std::vector<ddcnet::Model>{member(0.2), member(0.6)}); }

control::ScheduledExplorerParams scheduled() {
  control::ScheduledExplorerParams p;
  p.random.seed = 7;
  p.schedule.seed = 3;
  return p;
}

ActiveAcquisitionParams active() {
  ActiveAcquisitionParams a;
  a.enabled = true;
  a.fraction = 0.5;
  a.targets_kmh = {5.0, 10.0};
  a.levels_per_target = 5;
  a.neighborhood = 0.2;
  a.dwell_s = 2.0;
  return a;
}

control::ControlContext context(double time_s, double speed_kmh, double last_command_deg) {
  static const double ignored_target = 99.0;
  control::ControlContext ctx;
  ctx.time_s = time_s;
  ctx.state.speed_kmh = speed_kmh;
  ctx.target_kmh = std::span<const double>(&ignored_target, 1);
  ctx.last_command_deg = last_command_deg;
  return ctx;
}

TEST(ActiveExplorer, LevelSpreadIsZeroForAgreeingMembersAndGrowsWhereTheyDisagree) {
  const control::RandomExplorerParams random;
  const ddcnet::Ensemble same(std::vector<ddcnet::Model>{member(0.3), member(0.3)});
  EXPECT_DOUBLE_EQ(ActiveExplorer::level_spread(same, 10.0, 20.0, random, 8, 1), 0.0);
  const ddcnet::Ensemble e = disagreeing_ensemble();
  const double at5 = ActiveExplorer::level_spread(e, 5.0, 20.0, random, 8, 1);
  const double at10 = ActiveExplorer::level_spread(e, 10.0, 20.0, random, 8, 1);
  EXPECT_NEAR(at5, 0.2 * 5.0, 1e-9);  // |0.6 − 0.2| · v / 2, the same at every step
  EXPECT_NEAR(at10, 0.2 * 10.0, 1e-9);
}

TEST(ActiveExplorer, FollowsTheScheduleUntilTheSwitchThenFitsOnceOnTheRowsSoFar) {
  const double budget = 40.0;
  control::ScheduledExplorerParams first = scheduled();
  first.schedule.budget_s = budget * 0.5;
  control::ScheduledExplorer reference(first);
  int fits = 0;
  std::size_t rows_at_fit = 0;
  ActiveExplorer explorer(scheduled(), active(), budget, [&](const std::vector<ddcnet::StreamRow>& rows) {
    ++fits;
    rows_at_fit = rows.size();
    return disagreeing_ensemble();
  });
  double last = 12.0;
  const int ticks = static_cast<int>(std::lround(budget / kPeriod));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * kPeriod;
    const double speed = 0.1 * k;  // any speed: the rules only compare it with the target
    const control::ControlContext ctx = context(t, speed, last);
    const double u = explorer.step(ctx);
    if (t < budget * 0.5 - 1e-9) {
      ASSERT_EQ(u, reference.step(ctx)) << "tick " << k << ": the first part is the scheduled explorer's";
      EXPECT_EQ(explorer.current_target_kmh(), reference.current_target_kmh());
      EXPECT_EQ(fits, 0);
    }
    last = u;
  }
  EXPECT_EQ(fits, 1);
  EXPECT_EQ(rows_at_fit, static_cast<std::size_t>(std::lround(budget * 0.5 / kPeriod)));
  EXPECT_DOUBLE_EQ(explorer.switch_s(), 20.0);
}

TEST(ActiveExplorer, EachDwellGoesToTheCandidateOfHighestDiscountedSpread) {
  const ActiveAcquisitionParams a = active();
  ActiveExplorer explorer(scheduled(), a, 40.0, [](const std::vector<ddcnet::StreamRow>&) { return disagreeing_ensemble(); });
  double last = 12.0;
  for (int k = 0; k < 200; ++k) {
    const double u = explorer.step(context(k * kPeriod, 3.0, last));
    if (!explorer.dwells().empty() && std::abs(explorer.dwells().back().start_s - k * kPeriod) < 1e-9) {
      // A dwell's first command is the Random rule's first increment from c(level).
      EXPECT_LE(std::abs(u - explorer.dwells().back().command_deg), 2.0 + 1e-9) << "tick " << k;
      EXPECT_EQ(explorer.current_target_kmh(), explorer.dwells().back().level_kmh);
    }
    last = u;
  }
  // 20 s active in dwells of 2 s.
  const auto& dwells = explorer.dwells();
  ASSERT_EQ(dwells.size(), 10u);
  const auto& candidates = explorer.candidate_spreads();
  ASSERT_EQ(candidates.size(), 10u);  // 5 levels around each of 2 targets
  EXPECT_DOUBLE_EQ(candidates.front().first, 4.0);
  EXPECT_DOUBLE_EQ(candidates.back().first, 12.0);
  // The spread grows with speed here: the first dwell is at the highest level near the targets.
  EXPECT_DOUBLE_EQ(dwells.front().level_kmh, 12.0);
  // Every dwell is the argmax of spread / (1 + earlier dwells at that level).
  std::vector<int> visits(candidates.size(), 0);
  for (const auto& d : dwells) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < candidates.size(); ++i) {
      if (candidates[i].second / (1 + visits[i]) > candidates[best].second / (1 + visits[best])) best = i;
    }
    EXPECT_DOUBLE_EQ(d.level_kmh, candidates[best].first);
    ++visits[best];
  }
  EXPECT_EQ(visits.front(), 0) << "4 km/h has the least spread: no dwell of 10 goes there";
}

TEST(ActiveExplorer, RefusesAModelWithoutASpreadAndBadParametersByName) {
  const ddcnet::Ensemble one(member(0.3));
  EXPECT_THROW(ActiveExplorer(scheduled(), active(), 40.0, one, true), control::ControlError);
  ActiveExplorer fitted_one(scheduled(), active(), 40.0, [&](const std::vector<ddcnet::StreamRow>&) { return one; });
  double last = 12.0;
  bool threw = false;
  for (int k = 0; k < 200 && !threw; ++k) {
    try {
      last = fitted_one.step(context(k * kPeriod, 3.0, last));
    } catch (const control::ControlError& e) {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("at least 2"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(threw);
  ActiveAcquisitionParams bad = active();
  bad.fraction = 1.0;
  try {
    bad.validate();
    FAIL() << "fraction 1 accepted";
  } catch (const control::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("exploration.active.fraction = 1"), std::string::npos) << e.what();
  }
  bad = active();
  bad.targets_kmh = {5.0, -1.0};
  EXPECT_THROW(bad.validate(), control::ControlError);
}

TEST(ActiveExplorer, WithAGivenModelTheWholeBudgetIsActive) {
  ActiveExplorer explorer(scheduled(), active(), 10.0, disagreeing_ensemble(), true);
  double last = 12.0;
  for (int k = 0; k < 50; ++k) last = explorer.step(context(k * kPeriod, 3.0, last));
  EXPECT_DOUBLE_EQ(explorer.switch_s(), 0.0);
  ASSERT_EQ(explorer.dwells().size(), 5u);
  EXPECT_DOUBLE_EQ(explorer.dwells().front().start_s, 0.0);
}

}  // namespace
