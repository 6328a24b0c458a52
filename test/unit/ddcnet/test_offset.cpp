// Offset-free correction: the disturbance estimate, its anti-windup, the integral alternative,
// the optimizer's additive offset, and a closed loop that removes a model's steady bias.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ddc/ddcnet/offset_estimator.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr double kDt = 0.2;
constexpr double kTau = 2.0;
constexpr int kHorizon = 30;
constexpr std::array<double, 4> kState = {3.0, 0.1, 12.0, 0.5};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const DdcNetError& e) {
    return e.what();
  }
  return "no error";
}

OffsetParams filter_only(double max_offset_kmh = 3.0) {
  OffsetParams p;
  p.time_constant_s = kTau;
  p.max_offset_kmh = max_offset_kmh;
  return p;
}

// A world whose speed at each tick is the model's earlier one-step prediction plus a bias.
class BiasedWorld {
 public:
  explicit BiasedWorld(OffsetEstimator& estimator) : estimator_(estimator) {
    estimator_.record_prediction(std::array<double, 1>{last_prediction_kmh_});
  }
  // One tick: measure, update the estimate, then record the next prediction.
  double tick(double bias_kmh, double next_prediction_kmh) {
    const double offset = estimator_.update(last_prediction_kmh_ + bias_kmh, 0.0, kDt);
    estimator_.record_prediction(std::array<double, 1>{next_prediction_kmh});
    last_prediction_kmh_ = next_prediction_kmh;
    return offset;
  }

 private:
  OffsetEstimator& estimator_;
  double last_prediction_kmh_ = 4.0;
};

TEST(OffsetEstimator, IsFirstOrderAndConvergesToAConstantModelBias) {
  constexpr double kBias = 1.5;
  OffsetEstimator estimator(filter_only());
  // No prediction recorded yet: nothing to compare with, d stays 0.
  EXPECT_EQ(estimator.update(4.0, 0.0, kDt), 0.0);
  BiasedWorld world(estimator);
  EXPECT_DOUBLE_EQ(world.tick(kBias, 5.0), kBias * kDt / (kTau + kDt));
  constexpr int kTicks = 100;                                          // 20 s = 10 τ
  for (int n = 2; n <= kTicks; ++n) world.tick(kBias, 5.0 + 0.1 * n);  // a moving prediction
  const double expected = kBias * (1 - std::pow(kTau / (kTau + kDt), kTicks));
  EXPECT_NEAR(estimator.disturbance_kmh(), expected, 1e-12);
  EXPECT_NEAR(estimator.disturbance_kmh(), kBias, 1e-3);
  EXPECT_EQ(estimator.offset_kmh(), estimator.disturbance_kmh());  // no integral by default
}

TEST(OffsetEstimator, AntiWindupClampsTheEstimateAndRecoversAtOnce) {
  constexpr double kMax = 1.0;
  OffsetEstimator estimator(filter_only(kMax));
  BiasedWorld world(estimator);
  for (int n = 0; n < 50; ++n) world.tick(10.0, 4.0);
  EXPECT_EQ(estimator.disturbance_kmh(), kMax);
  // The bias vanishes: the estimate decays from the clamp, not from a wound-up 10 km/h.
  world.tick(0.0, 4.0);
  EXPECT_DOUBLE_EQ(estimator.disturbance_kmh(), kMax * kTau / (kTau + kDt));
  for (int n = 0; n < 50; ++n) world.tick(-10.0, 4.0);
  EXPECT_EQ(estimator.disturbance_kmh(), -kMax);
}

TEST(OffsetEstimator, KStepResidualComparesWithThePredictionMadeKTicksAgo) {
  OffsetParams p = filter_only(100.0);
  p.prediction_lag_ticks = 3;
  OffsetEstimator estimator(p);
  // Solve n predicts 10n for the tick n+3 (element k−1 = 2); the other elements are decoys.
  for (int n = 0; n < 3; ++n) {
    EXPECT_EQ(estimator.update(0.0, 0.0, kDt), 0.0);  // fewer than k predictions so far
    estimator.record_prediction(std::array<double, 3>{-1.0, -2.0, 10.0 * n});
  }
  // Tick 3: measured 7, predicted at tick 0 for it: 0 → residual 7.
  EXPECT_DOUBLE_EQ(estimator.update(7.0, 0.0, kDt), 7.0 * kDt / (kTau + kDt));
  estimator.record_prediction(std::array<double, 3>{0.0, 0.0, 30.0});
  // Tick 4: measured 10, predicted at tick 1: 10 → residual 0, d decays.
  const double before = estimator.disturbance_kmh();
  EXPECT_DOUBLE_EQ(estimator.update(10.0, 0.0, kDt), before * kTau / (kTau + kDt));
}

TEST(OffsetEstimator, IntegralActsOnTheTrackingErrorAndIsClamped) {
  OffsetParams p = filter_only();
  p.ki_per_s = 0.5;
  p.max_integral_kmh = 0.5;
  OffsetEstimator estimator(p);
  // Car 2 km/h too slow: i grows by ki · 2 · dt = 0.2 per tick, the offset falls by as much.
  EXPECT_DOUBLE_EQ(estimator.update(8.0, 10.0, kDt), -0.2);
  EXPECT_DOUBLE_EQ(estimator.update(8.0, 10.0, kDt), -0.4);
  EXPECT_DOUBLE_EQ(estimator.update(8.0, 10.0, kDt), -0.5);  // clamped
  EXPECT_EQ(estimator.integral_kmh(), 0.5);
  EXPECT_DOUBLE_EQ(estimator.update(11.0, 10.0, kDt), -0.4);  // unwinds on the first reversal
  estimator.reset();
  EXPECT_EQ(estimator.offset_kmh(), 0.0);
}

TEST(OffsetEstimator, ConditionalIntegrationIgnoresTheRiseFromRest) {
  OffsetParams p = filter_only();
  p.ki_per_s = 0.5;
  p.max_integral_kmh = 2.0;
  p.integrate_within_fraction = 0.2;  // integrate only within ±2 km/h of a 10 km/h target
  OffsetEstimator estimator(p);
  // From rest to 7 km/h: 3..10 km/h of error, outside the band, charges nothing.
  for (double v : {0.0, 2.0, 4.0, 7.0}) EXPECT_EQ(estimator.update(v, 10.0, kDt), 0.0) << v;
  // At 8.5 km/h (1.5 km/h error, inside): ki · 1.5 · dt = 0.15 per tick.
  EXPECT_DOUBLE_EQ(estimator.update(8.5, 10.0, kDt), -0.15);
  EXPECT_DOUBLE_EQ(estimator.update(8.5, 10.0, kDt), -0.3);
  // An overshoot far out of the band holds the integral where it is.
  EXPECT_DOUBLE_EQ(estimator.update(13.0, 10.0, kDt), -0.3);
  // Without the band, the same rise would have wound the integral up to its bound.
  p.integrate_within_fraction = 0;
  OffsetEstimator always(p);
  for (double v : {0.0, 2.0, 4.0, 7.0}) always.update(v, 10.0, kDt);
  EXPECT_EQ(always.integral_kmh(), 2.0);
}

TEST(OffsetEstimator, PerStepEstimatesABiasThatGrowsAlongTheHorizon) {
  // A model whose k-step prediction is b·k too low (e.g. it misses a steady acceleration):
  // the car holds 5 km/h, every solve predicts 5 − b·k for step k. Each d_k must converge to
  // its own b·k; one offset from one lag could only match one of them.
  constexpr int kSteps = 6;
  constexpr double kB = 0.25;
  OffsetParams p = filter_only(100.0);
  p.per_step = true;
  OffsetEstimator estimator(p);
  EXPECT_TRUE(estimator.offsets_kmh().empty());  // no prediction recorded yet
  std::array<double, kSteps> prediction{};
  for (int k = 1; k <= kSteps; ++k) prediction[k - 1] = 5.0 - kB * k;
  estimator.record_prediction(prediction);
  // Tick 1: only the 1-step residual exists (0.25); d_2.. have not moved yet.
  estimator.update(5.0, 5.0, kDt);
  std::span<const double> d = estimator.offsets_kmh();
  ASSERT_EQ(d.size(), static_cast<std::size_t>(kSteps));
  EXPECT_DOUBLE_EQ(d[0], kB * kDt / (kTau + kDt));
  for (int k = 2; k <= kSteps; ++k) EXPECT_EQ(d[k - 1], 0.0) << k;
  estimator.record_prediction(prediction);
  constexpr int kTicks = 150;  // 30 s = 15 τ
  for (int n = 2; n <= kTicks; ++n) {
    estimator.update(5.0, 5.0, kDt);
    estimator.record_prediction(prediction);
  }
  d = estimator.offsets_kmh();
  for (int k = 1; k <= kSteps; ++k) {
    // d_k has seen kTicks − k + 1 residuals of b·k.
    const double expected = kB * k * (1 - std::pow(kTau / (kTau + kDt), kTicks - k + 1));
    EXPECT_NEAR(d[k - 1], expected, 1e-12) << k;
    EXPECT_NEAR(d[k - 1], kB * k, 1e-3) << k;
  }
  EXPECT_EQ(estimator.offset_kmh(), d[0]);  // the scalar view is step 1's
}

TEST(OffsetEstimator, PerStepComparesEachStepWithThePredictionMadeThatManyTicksAgo) {
  OffsetParams p = filter_only(100.0);
  p.per_step = true;
  p.ki_per_s = 0.5;  // the integral is subtracted from every step alike
  OffsetEstimator estimator(p);
  // Solve n predicts 100n + k for its step k.
  const auto predict = [&](int n) {
    estimator.record_prediction(std::array<double, 3>{100.0 * n + 1, 100.0 * n + 2, 100.0 * n + 3});
  };
  predict(0);
  estimator.update(0.0, 0.0, kDt);
  predict(1);
  estimator.update(0.0, 0.0, kDt);
  predict(2);
  // Tick 3, measured 300: step 1 from solve 2 (201), step 2 from solve 1 (102), step 3 from
  // solve 0 (3); the car is 1 km/h below a 301 km/h target, so i = ki · 1 · dt = 0.1.
  const double g = kDt / (kTau + kDt);
  const double d1_before = estimator.offsets_kmh()[0];
  const double d2_before = estimator.offsets_kmh()[1];
  estimator.update(300.0, 301.0, kDt);
  const std::span<const double> d = estimator.offsets_kmh();
  EXPECT_DOUBLE_EQ(d[0], d1_before + g * ((300.0 - 201.0) - d1_before) - 0.1);
  EXPECT_DOUBLE_EQ(d[1], d2_before + g * ((300.0 - 102.0) - d2_before) - 0.1);
  EXPECT_DOUBLE_EQ(d[2], g * (300.0 - 3.0) - 0.1);  // its first residual
  // A model with another horizon starts the estimate over at that length.
  estimator.record_prediction(std::array<double, 2>{1.0, 2.0});
  ASSERT_EQ(estimator.offsets_kmh().size(), 2u);
  EXPECT_EQ(estimator.disturbance_kmh(), 0.0);
}

TEST(OffsetEstimator, ScalarModeHandsOutOneOffset) {
  OffsetEstimator estimator(filter_only());
  BiasedWorld world(estimator);
  world.tick(1.0, 4.0);
  const std::span<const double> d = estimator.offsets_kmh();
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0], estimator.offset_kmh());
}

TEST(OffsetEstimator, RejectsBadParametersAndInput) {
  OffsetParams p;
  p.time_constant_s = 0;
  EXPECT_EQ(error_of([&] { OffsetEstimator{p}; }), "offset: time_constant_s = 0: must be > 0");
  p = {};
  p.prediction_lag_ticks = 0;
  EXPECT_EQ(error_of([&] { OffsetEstimator{p}; }),
            "offset: prediction_lag_ticks = 0: must be >= 1");
  OffsetEstimator estimator;
  EXPECT_EQ(error_of([&] { estimator.update(1.0, 1.0, 0.0); }), "offset: dt_s = 0: must be > 0");
  EXPECT_EQ(error_of([&] { estimator.record_prediction({}); }),
            "offset: record_prediction got 0 predictions, prediction_lag_ticks needs >= 1");
}

// s_k = 0.5 u_k + 5 with an offset of 2: the loss wants 0.5 u + 5 + 2 = 15 → u ≡ 16°.
TEST(DdcOptimizerOffset, TheOffsetShiftsTheOptimumAndNotThePrediction) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 0.5, 5.0), OptimizerParams{});
  const double target = 15.0;
  const double offset = 2.0;
  DdcOptimizer::Solution s{};
  for (int i = 0; i < 15; ++i)
    s = optimizer.solve(kState, std::span(&target, 1), std::span(&offset, 1));
  for (double u : s.commands_deg) EXPECT_NEAR(u, 16.0, 0.3);
  EXPECT_NEAR(s.predicted_kmh[0], 0.5 * s.commands_deg[0] + 5.0, 1e-4);  // the model's own
  EXPECT_LE(s.loss, 0.02);
}

TEST(DdcOptimizerOffset, NoOffsetIsThePaperSolveBitForBit) {
  const Model model = test::random_model(NetworkShape{}, 31);
  DdcOptimizer paper(model, OptimizerParams{});
  DdcOptimizer empty(model, OptimizerParams{});
  DdcOptimizer zero(model, OptimizerParams{});
  const double target = 9.0;
  const double no_offset = 0.0;
  for (int i = 0; i < 3; ++i) {
    const auto a = paper.solve(kState, std::span(&target, 1));
    const auto b = empty.solve(kState, std::span(&target, 1), {});
    const auto c = zero.solve(kState, std::span(&target, 1), std::span(&no_offset, 1));
    EXPECT_TRUE(std::equal(a.commands_deg.begin(), a.commands_deg.end(), b.commands_deg.begin()));
    EXPECT_TRUE(std::equal(a.commands_deg.begin(), a.commands_deg.end(), c.commands_deg.begin()));
    EXPECT_EQ(a.loss, c.loss);
  }
}

TEST(DdcOptimizerOffset, RejectsAnOffsetOfTheWrongSize) {
  DdcOptimizer optimizer(test::linear_model(kHorizon, 1.0, 0.0), OptimizerParams{});
  const double target = 1.0;
  const std::array<double, 2> two = {1.0, 2.0};
  EXPECT_EQ(error_of([&] { optimizer.solve(kState, std::span(&target, 1), two); }),
            "optimizer: offset has 2 values, needs 1 (constant) or the horizon 30");
}

// The plant is the model plus a constant 2 km/h: v_{t+1} = 0.5 u_t + 5 + 2. Alone, the
// optimizer settles 2 km/h too fast; with the estimate the error goes (almost) to zero.
TEST(DdcOptimizerOffset, ClosedLoopRemovesTheSteadyErrorOfABiasedModel) {
  constexpr double kBias = 2.0;
  constexpr double kTarget = 15.0;
  constexpr int kTicks = 150;
  const auto final_error = [&](bool corrected) {
    DdcOptimizer optimizer(test::linear_model(kHorizon, 0.5, 5.0), OptimizerParams{});
    OffsetEstimator estimator(filter_only());
    double v = 0;
    for (int t = 0; t < kTicks; ++t) {
      const double offset = estimator.update(v, kTarget, kDt);
      const auto s = corrected
                         ? optimizer.solve(kState, std::span(&kTarget, 1), std::span(&offset, 1))
                         : optimizer.solve(kState, std::span(&kTarget, 1));
      estimator.record_prediction(s.predicted_kmh);
      v = 0.5 * s.commands_deg[0] + 5.0 + kBias;
    }
    return v - kTarget;
  };
  EXPECT_NEAR(final_error(false), kBias, 0.3);
  EXPECT_NEAR(final_error(true), 0.0, 0.15);
}

// A learned model on a plant whose gain dropped by 20 % since the training data (a heavier
// car, a worn belt): the paper's loop settles about 1.4 km/h slow; the estimate with the
// integral on the tracking error removes that (measured with training seed 42: mean error
// −1.40 km/h without correction, +0.006 km/h with it; rms 1.40 vs 0.05 km/h).
TEST(DdcOptimizerOffset, EstimateAndIntegralRemoveTheSteadyErrorOfALearnedModel) {
  constexpr double kTarget = 10.0;
  constexpr int kTicks = 200;        // 40 s at 5 Hz
  constexpr int kSettledFrom = 120;  // judge the last 16 s
  const test::LagPlant plant{};
  const Model model =
      train(test::synthetic_stream(1000, 42, plant), NetworkShape{}, TrainOptions{}).model;
  const auto mean_error = [&](bool corrected) {
    DdcOptimizer optimizer(model, OptimizerParams{});
    OffsetParams params;
    params.ki_per_s = 0.3;
    OffsetEstimator estimator(params);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, plant.noise_kmh);
    std::vector<double> sent(kTicks, 0.0);
    double v = 0, prev_measured = 0, prev_angle = 0, angle = 0, error_sum = 0;
    for (int k = 0; k < kTicks; ++k) {
      const double measured = v + noise(rng);
      const std::array<double, 4> state = {
          measured, k == 0 ? 0.0 : (measured - prev_measured) / test::kTickS / 3.6, angle,
          k == 0 ? 0.0 : (angle - prev_angle) / test::kTickS};
      const double offset = estimator.update(measured, kTarget, test::kTickS);
      const auto solution =
          corrected ? optimizer.solve(state, std::span(&kTarget, 1), std::span(&offset, 1))
                    : optimizer.solve(state, std::span(&kTarget, 1));
      estimator.record_prediction(solution.predicted_kmh);
      sent[static_cast<std::size_t>(k)] = solution.commands_deg[0];
      prev_measured = measured;
      prev_angle = angle;
      angle = solution.commands_deg[0];
      const int delayed = k - plant.delay_ticks;
      const double u_eff = delayed >= 0 ? sent[static_cast<std::size_t>(delayed)] : 0.0;
      v += test::kTickS / plant.tau_s * (0.8 * plant.gain_kmh_per_deg * u_eff - v);
      if (k >= kSettledFrom) error_sum += v - kTarget;
    }
    return error_sum / (kTicks - kSettledFrom);
  };
  const double paper = mean_error(false);
  const double corrected = mean_error(true);
  RecordProperty("paper_mean_error_kmh", std::to_string(paper));
  RecordProperty("corrected_mean_error_kmh", std::to_string(corrected));
  EXPECT_LT(paper, -0.8);
  EXPECT_LT(std::abs(corrected), 0.1);
}

}  // namespace
}  // namespace ddc::ddcnet
