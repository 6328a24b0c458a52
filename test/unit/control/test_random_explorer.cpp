#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "control_test_support.hpp"
#include "ddc/control/random_explorer.hpp"

namespace ddc::control {
namespace {

using test::error_message;
using test::kExactTol;
using test::Ticker;

constexpr double kTargetKmh = 5.0;
constexpr double kBelowKmh = 3.0;
constexpr double kAboveKmh = 7.0;

/// A fixed increment (step_min = step_max) makes every command hand-computable.
RandomExplorerParams fixed_step(double step_deg, double initial_deg) {
  RandomExplorerParams params;
  params.step_min_deg = step_deg;
  params.step_max_deg = step_deg;
  params.initial_deg = initial_deg;
  return params;
}

/// Increments of `ticks` steps at one speed, with limits far away so nothing clips.
std::vector<double> unclipped_increments(double speed_kmh, int ticks, std::uint64_t seed) {
  RandomExplorerParams params;
  params.u_min_deg = -1e6;
  params.u_max_deg = 1e6;
  params.initial_deg = 0.0;
  params.seed = seed;
  RandomExplorer explorer(params);
  Ticker ticker(explorer);
  std::vector<double> increments;
  double previous_deg = params.initial_deg;
  for (int k = 0; k < ticks; ++k) {
    const double u_deg = ticker.step(speed_kmh, kTargetKmh);
    increments.push_back(u_deg - previous_deg);
    previous_deg = u_deg;
  }
  return increments;
}

std::vector<double> commands(RandomExplorer& explorer, int ticks) {
  Ticker ticker(explorer);
  std::vector<double> out;
  // Alternate below/above the target so both branches consume draws.
  for (int k = 0; k < ticks; ++k)
    out.push_back(ticker.step(k % 3 == 0 ? kAboveKmh : kBelowKmh, kTargetKmh));
  return out;
}

TEST(RandomExplorer, AddsTheIncrementAtOrBelowTheTarget) {
  RandomExplorer explorer(fixed_step(1.5, 12.0));
  Ticker ticker(explorer);
  EXPECT_NEAR(ticker.step(kTargetKmh, kTargetKmh), 13.5, kExactTol);  // v == target counts as below
  EXPECT_NEAR(ticker.step(kBelowKmh, kTargetKmh), 15.0, kExactTol);
}

TEST(RandomExplorer, SubtractsTheIncrementAboveTheTarget) {
  RandomExplorer explorer(fixed_step(1.5, 12.0));
  Ticker ticker(explorer);
  EXPECT_NEAR(ticker.step(kAboveKmh, kTargetKmh), 10.5, kExactTol);
  EXPECT_NEAR(ticker.step(kAboveKmh, kTargetKmh), 9.0, kExactTol);
}

TEST(RandomExplorer, IncrementsBelowTheTargetStayInsideAndSpanTheirBounds) {
  const std::vector<double> steps = unclipped_increments(kBelowKmh, 5000, 3);
  const auto [min_it, max_it] = std::minmax_element(steps.begin(), steps.end());
  EXPECT_GE(*min_it, -1.0);
  EXPECT_LT(*max_it, 2.0);
  EXPECT_LT(*min_it, -0.99);  // the whole [−1, 2) is used, not a corner of it
  EXPECT_GT(*max_it, 1.99);
  const double mean_deg =
      std::accumulate(steps.begin(), steps.end(), 0.0) / static_cast<double>(steps.size());
  EXPECT_NEAR(mean_deg, 0.5, 0.05);  // U(−1, 2) has mean 0.5 (σ of the mean here ≈ 0.012)
}

TEST(RandomExplorer, IncrementsAboveTheTargetAreTheMirroredRange) {
  const std::vector<double> steps = unclipped_increments(kAboveKmh, 5000, 3);
  const auto [min_it, max_it] = std::minmax_element(steps.begin(), steps.end());
  EXPECT_GT(*min_it, -2.0);
  EXPECT_LE(*max_it, 1.0);
  EXPECT_LT(*min_it, -1.99);
  EXPECT_GT(*max_it, 0.99);
}

TEST(RandomExplorer, ClipsAtTheUpperLimit) {
  RandomExplorer explorer(fixed_step(2.0, 49.0));
  Ticker ticker(explorer);
  EXPECT_DOUBLE_EQ(ticker.step(kBelowKmh, kTargetKmh), 50.0);
  EXPECT_DOUBLE_EQ(ticker.step(kBelowKmh, kTargetKmh), 50.0);
  EXPECT_DOUBLE_EQ(ticker.step(kAboveKmh, kTargetKmh), 48.0);  // from the clipped 50, not from 53
}

TEST(RandomExplorer, ClipsAtTheLowerLimit) {
  RandomExplorer explorer(fixed_step(2.0, 1.0));
  Ticker ticker(explorer);
  EXPECT_DOUBLE_EQ(ticker.step(kAboveKmh, kTargetKmh), 0.0);
  EXPECT_DOUBLE_EQ(ticker.step(kAboveKmh, kTargetKmh), 0.0);
  EXPECT_DOUBLE_EQ(ticker.step(kBelowKmh, kTargetKmh), 2.0);
}

TEST(RandomExplorer, SameSeedGivesTheSameSequence) {
  RandomExplorerParams params;
  params.seed = 7;
  RandomExplorer first(params);
  RandomExplorer second(params);
  EXPECT_EQ(commands(first, 300), commands(second, 300));
}

TEST(RandomExplorer, DifferentSeedsGiveDifferentSequences) {
  RandomExplorerParams params;
  params.seed = 7;
  RandomExplorer first(params);
  params.seed = 8;
  RandomExplorer second(params);
  EXPECT_NE(commands(first, 300), commands(second, 300));
}

TEST(RandomExplorer, ResetRestartsTheSequenceFromTheSeed) {
  RandomExplorer explorer{RandomExplorerParams{}};
  const std::vector<double> before = commands(explorer, 100);
  explorer.reset();
  EXPECT_EQ(commands(explorer, 100), before);
}

TEST(RandomExplorer, RejectsAnEmptyTarget) {
  RandomExplorer explorer{RandomExplorerParams{}};
  EXPECT_EQ(error_message([&] { explorer.step(ControlContext{}); }),
            "random: ctx.target_kmh is empty: needs >= 1 value");
}

TEST(RandomExplorerParams, DefaultsAreTheDesignRule) {
  const RandomExplorerParams params;
  EXPECT_DOUBLE_EQ(params.step_min_deg, -1.0);
  EXPECT_DOUBLE_EQ(params.step_max_deg, 2.0);
  EXPECT_DOUBLE_EQ(params.u_min_deg, 0.0);
  EXPECT_DOUBLE_EQ(params.u_max_deg, 50.0);
  EXPECT_NO_THROW(params.validate());
}

TEST(RandomExplorerParams, RejectsBadFieldsNamingFieldAndValue) {
  RandomExplorerParams params;
  params.step_min_deg = 3.0;
  EXPECT_EQ(error_message([&] { RandomExplorer{params}; }),
            "random.step_min_deg = 3: must be <= random.step_max_deg (2)");
  params = RandomExplorerParams{};
  params.initial_deg = -1.0;
  EXPECT_EQ(error_message([&] { params.validate(); }),
            "random.initial_deg = -1: must be in [0, 50]");
}

}  // namespace
}  // namespace ddc::control
