// The control optimizer on models whose optimal sequence is known.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "ddc/ddcnet/optimizer.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kHorizon = 30;
constexpr std::array<double, 4> kState = {3.0, 0.1, 12.0, 0.5};

// Runs `solves` control steps with the same state and target.
DdcOptimizer::Solution run(DdcOptimizer& optimizer, int solves, std::span<const double> target) {
  DdcOptimizer::Solution solution{};
  for (int i = 0; i < solves; ++i) solution = optimizer.solve(kState, target);
  return solution;
}

OptimizerParams no_updates(double delta_u) {
  OptimizerParams p;
  p.n1 = 0;
  p.n2 = 0;
  p.delta_u_batch_deg = delta_u;
  return p;
}

double max_abs_error(std::span<const double> values, const Eigen::VectorXd& expected) {
  double worst = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    worst = std::max(worst, std::abs(values[k] - expected(static_cast<Eigen::Index>(k))));
  }
  return worst;
}

// s_k = 0.5 u_k + 5: target 15 km/h is reached exactly by u ≡ 20°. From a random constant
// fill, one solve moves each element at most (N_1 β_1 + N_2 β_2)/√N ≈ 7°, so a few solves
// are needed; then normalized steps of β_2 = 0.5° on 30 elements dither by ~0.1°.
TEST(DdcOptimizer, ReachesTheKnownOptimumOfALinearModel) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 0.5, 5.0), OptimizerParams{});
  const double target = 15.0;
  const auto solution = run(optimizer, 15, std::span(&target, 1));
  EXPECT_LE(max_abs_error(solution.commands_deg, Eigen::VectorXd::Constant(kHorizon, 20.0)), 0.3);
  EXPECT_LE(max_abs_error(solution.predicted_kmh, Eigen::VectorXd::Constant(kHorizon, 15.0)), 0.15);
  EXPECT_LE(solution.loss, 0.02);
}

TEST(DdcOptimizer, TracksATargetThatVariesOverTheHorizon) {
  OptimizerParams p;
  p.alpha = 0;
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), p);
  Eigen::VectorXd target(kHorizon);
  for (int k = 0; k < kHorizon; ++k) target(k) = 10.0 + 0.5 * k;  // ramp 10 → 24.5 km/h
  const auto solution = run(optimizer, 15, std::span(target.data(), kHorizon));
  EXPECT_LE(max_abs_error(solution.commands_deg, target), 0.3);  // u* = target for s = u
}

// With s = u the loss is quadratic: L = |u − T|²/N + w |D u|², w = α (π/180)² / (N − 1), D the
// forward difference. Its minimum solves (I/N + w DᵀD) u = T/N; the test computes that
// directly, so the radian conversion, the mean over N − 1 pairs and the gradient all count.
TEST(DdcOptimizer, SmoothnessTermGivesTheKnownRegularizedOptimum) {
  OptimizerParams p;
  p.alpha = 3000;  // large enough that the smoothing is many times the tolerance
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), p);
  Eigen::VectorXd target(kHorizon);
  for (int k = 0; k < kHorizon; ++k) target(k) = k < kHorizon / 2 ? 10.0 : 30.0;

  const double w = p.alpha * std::pow(std::numbers::pi / 180.0, 2) / (kHorizon - 1);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(kHorizon - 1, kHorizon);
  for (int k = 0; k + 1 < kHorizon; ++k) {
    d(k, k) = -1;
    d(k, k + 1) = 1;
  }
  const Eigen::MatrixXd h =
      Eigen::MatrixXd::Identity(kHorizon, kHorizon) / kHorizon + w * d.transpose() * d;
  const Eigen::VectorXd optimum = h.ldlt().solve(target / kHorizon);
  ASSERT_GT(max_abs_error(std::span(target.data(), kHorizon), optimum), 2.0);  // visibly smoothed

  DdcOptimizer::Solution solution{};
  for (int i = 0; i < 20; ++i) {
    solution = optimizer.solve(kState, std::span(target.data(), kHorizon));
  }
  EXPECT_LE(max_abs_error(solution.commands_deg, optimum), 0.3);
  const double optimal_loss =
      (optimum - target).squaredNorm() / kHorizon + w * (d * optimum).squaredNorm();
  EXPECT_NEAR(solution.loss, optimal_loss, 0.01 * optimal_loss);
}

TEST(DdcOptimizer, ClipsToTheCommandLimits) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 0.5, 5.0), OptimizerParams{});
  const double unreachable_high = 100.0;  // would need u = 190°
  auto solution = run(optimizer, 10, std::span(&unreachable_high, 1));
  for (double u : solution.commands_deg) EXPECT_EQ(u, 50.0);
  const double unreachable_low = -10.0;  // would need u = −30°
  solution = run(optimizer, 10, std::span(&unreachable_low, 1));
  for (double u : solution.commands_deg) EXPECT_EQ(u, 0.0);
}

TEST(DdcOptimizer, WarmStartIsShiftedByOneWithTheLastValueRepeated) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), no_updates(0.0));
  std::vector<double> ramp(kHorizon);
  for (int k = 0; k < kHorizon; ++k) ramp[static_cast<std::size_t>(k)] = k;
  optimizer.set_warm_start(ramp);
  const double target = 10.0;
  auto solution = optimizer.solve(kState, std::span(&target, 1));
  for (int k = 0; k < kHorizon; ++k) {
    EXPECT_EQ(solution.commands_deg[static_cast<std::size_t>(k)], std::min(k + 1, kHorizon - 1))
        << k;
  }
  solution = optimizer.solve(kState, std::span(&target, 1));  // its own result shifts too
  EXPECT_EQ(solution.commands_deg[0], 2.0);
  EXPECT_EQ(solution.commands_deg[kHorizon - 1], kHorizon - 1.0);
}

TEST(DdcOptimizer, FirstStepPicksTheBestOfConstantSequencesInRange) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), no_updates(5.0));
  const double target = 25.0;
  const auto first = optimizer.solve(kState, std::span(&target, 1));
  const double u0 = first.commands_deg[0];
  EXPECT_GE(u0, 0.0);
  EXPECT_LE(u0, 50.0);
  for (double u : first.commands_deg) EXPECT_EQ(u, u0);  // constant, no noise on the first step
  // The best of 10 uniform draws in [0, 50] is within a few degrees of 25 (P(> 10°) < 1e-3).
  EXPECT_LE(std::abs(u0 - 25.0), 10.0);

  optimizer.reset();  // forget the warm start: again a constant fill, from new random numbers
  const auto again = optimizer.solve(kState, std::span(&target, 1));
  for (double u : again.commands_deg) EXPECT_EQ(u, again.commands_deg[0]);
  EXPECT_NE(again.commands_deg[0], u0);
}

// Horizon 1 makes the stage-1 candidates observable: with s = u and a target above them, the
// best is the largest of the warm copy and its N_batch noisy copies.
TEST(DdcOptimizer, NoisyCopiesStayWithinDeltaAndAreClipped) {
  DdcOptimizer optimizer(test::linear_model(1, 1.0, 0.0), no_updates(5.0));
  const double target = 100.0;
  const std::array<double, 1> mid = {25.0};
  optimizer.set_warm_start(mid);
  const double best = optimizer.solve(kState, std::span(&target, 1)).commands_deg[0];
  EXPECT_GT(best, 25.0);  // some copy drew positive noise (P = 1 − 2⁻¹⁰)
  EXPECT_LE(best, 30.0);
  const std::array<double, 1> near_top = {48.0};
  optimizer.set_warm_start(near_top);
  EXPECT_EQ(optimizer.solve(kState, std::span(&target, 1)).commands_deg[0], 50.0);
}

TEST(DdcOptimizer, SameSeedGivesTheSameSequence) {
  const Model model = test::random_model(NetworkShape{}, 3);
  DdcOptimizer a(model, OptimizerParams{});
  DdcOptimizer b(model, OptimizerParams{});
  OptimizerParams other;
  other.seed = 2;
  DdcOptimizer c(model, other);
  const double target = 10.0;
  for (int i = 0; i < 3; ++i) {
    const auto sa = a.solve(kState, std::span(&target, 1));
    const auto sb = b.solve(kState, std::span(&target, 1));
    EXPECT_TRUE(
        std::equal(sa.commands_deg.begin(), sa.commands_deg.end(), sb.commands_deg.begin()));
    EXPECT_EQ(sa.loss, sb.loss);
  }
  const auto sa = a.solve(kState, std::span(&target, 1));
  const auto sc = c.solve(kState, std::span(&target, 1));
  EXPECT_FALSE(std::equal(sa.commands_deg.begin(), sa.commands_deg.end(), sc.commands_deg.begin()));
}

TEST(DdcOptimizer, PredictionIsTheModelsPredictionOfTheReturnedSequence) {
  const Model model = test::random_model(NetworkShape{}, 4);
  DdcOptimizer optimizer(model, OptimizerParams{});
  const double target = 9.0;
  const auto solution = optimizer.solve(kState, std::span(&target, 1));
  const std::vector<double> expected = model.predict(kState, solution.commands_deg);
  for (int k = 0; k < kHorizon; ++k) {
    EXPECT_NEAR(solution.predicted_kmh[static_cast<std::size_t>(k)],
                expected[static_cast<std::size_t>(k)], 1e-3);
  }
}

TEST(DdcOptimizer, HotSwapKeepsTheWarmStartOnlyForTheSameHorizon) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), no_updates(0.0));
  std::vector<double> ramp(kHorizon);
  for (int k = 0; k < kHorizon; ++k) ramp[static_cast<std::size_t>(k)] = k;
  optimizer.set_warm_start(ramp);
  optimizer.set_model(test::linear_model(kHorizon, 2.0, 0.0));
  const double target = 10.0;
  auto solution = optimizer.solve(kState, std::span(&target, 1));
  EXPECT_EQ(solution.commands_deg[0], 1.0);   // shifted warm start survived
  EXPECT_EQ(solution.predicted_kmh[0], 2.0);  // the new model predicted it
  optimizer.set_model(test::linear_model(10, 1.0, 0.0));
  solution = optimizer.solve(kState, std::span(&target, 1));
  ASSERT_EQ(solution.commands_deg.size(), 10u);
  for (double u : solution.commands_deg)
    EXPECT_EQ(u, solution.commands_deg[0]);  // first step again
}

TEST(DdcOptimizer, RejectsBadInputsAndParameters) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), OptimizerParams{});
  const std::array<double, 2> two = {1.0, 2.0};
  const auto message = [&](auto&& call) -> std::string {
    try {
      call();
    } catch (const DdcNetError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(message([&] { optimizer.solve(two, two); }),
            "optimizer: state has 2 values, model needs 4");
  EXPECT_EQ(message([&] { optimizer.solve(kState, two); }),
            "optimizer: target has 2 values, needs 1 (constant) or the horizon 30");
  const double nan = std::nan("");
  EXPECT_EQ(message([&] { optimizer.solve(kState, std::span(&nan, 1)); }),
            "optimizer: target_kmh[0] = nan: must be finite");
  OptimizerParams bad;
  bad.u_max_deg = -1;
  EXPECT_EQ(message([&] { DdcOptimizer(test::linear_model(kHorizon, 1.0, 0.0), bad); }),
            "optimizer: u_max_deg = -1: must be >= u_min_deg and finite");
  bad = {};
  bad.n_batch = 0;
  EXPECT_EQ(message([&] { DdcOptimizer(test::linear_model(kHorizon, 1.0, 0.0), bad); }),
            "optimizer: n_batch = 0: must be >= 1");
}

}  // namespace
}  // namespace ddc::ddcnet
