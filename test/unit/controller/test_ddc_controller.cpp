// DdcController: the DDC mode behind control::Controller (components/controller).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "ddc/controller/ddc_controller.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/optimizer.hpp"

namespace {

using ddc::controller::DdcController;
namespace control = ddc::control;
namespace ddcnet = ddc::ddcnet;

constexpr int kHorizon = 5;
constexpr double kPeriodS = 0.2;
// The optimizer runs in single precision; predictions agree with Model::predict (double) to this.
constexpr double kPredictionToleranceKmh = 1e-3;

/// A small hand-built model: random (seeded) weights, standardization that puts typical
/// physical values near 0 so the sigmoids are not saturated.
ddcnet::Model make_model(std::uint64_t seed, int state_dim = 4, int horizon = kHorizon,
                         ddcnet::StateLayout layout = {}) {
  ddcnet::NetworkShape shape;
  shape.horizon = horizon;
  shape.state_dim = state_dim;
  shape.state_layout = layout;
  shape.hidden = {8, 6};
  ddcnet::Standardization st;
  st.state_mean = Eigen::VectorXd::Constant(state_dim, 1.0);
  st.state_std = Eigen::VectorXd::LinSpaced(state_dim, 2.0, 5.0);
  st.command_mean = 20.0;
  st.command_std = 10.0;
  st.output_mean = 6.0;
  st.output_std = 4.0;
  return ddcnet::Model(shape, st, ddcnet::initial_params(shape, seed));
}

ddcnet::OptimizerParams optimizer_params() {
  ddcnet::OptimizerParams p;  // the paper's values
  p.seed = 7;
  return p;
}

ddc::controller::DdcParams ddc_params() {
  ddc::controller::DdcParams p;
  p.optimizer = optimizer_params();
  return p;
}

/// Distinct, non-symmetric values so that any reordering of the state changes the prediction.
const control::ControlState kState{6.5, 0.8, 24.0, -3.0};

control::ControlContext context(double time_s, const std::vector<double>& target_kmh,
                                const control::ControlState& state = kState) {
  control::ControlContext ctx;
  ctx.time_s = time_s;
  ctx.state = state;
  ctx.target_kmh = target_kmh;
  ctx.last_command_deg = 20.0;
  return ctx;
}

std::vector<double> predict(const ddcnet::Model& model, const std::vector<double>& state,
                            const std::vector<double>& commands_deg) {
  return model.predict(state, commands_deg);
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

TEST(DdcController, PassesStateToTheModelAsSpeedAccelAnkleAnkleVelocity) {
  const ddcnet::Model model = make_model(1);
  DdcController controller(model, ddc_params());
  const std::vector<double> target{8.0};
  controller.step(context(0.0, target));

  const DdcController::Solution& s = controller.last_solution();
  ASSERT_TRUE(s.valid);
  ASSERT_EQ(s.predicted_kmh.size(), static_cast<std::size_t>(kHorizon));
  // The predictions the optimizer reports are the model's for the state in the stream order…
  const std::vector<double> in_order{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                     kState.ankle_vel_dps};
  EXPECT_LT(max_abs_difference(s.predicted_kmh, predict(model, in_order, s.commands_deg)),
            kPredictionToleranceKmh);
  // …and not for a permutation of it (so the check above can tell orders apart).
  const std::vector<double> swapped{kState.accel_mps2, kState.speed_kmh, kState.ankle_vel_dps,
                                    kState.ankle_deg};
  EXPECT_GT(max_abs_difference(s.predicted_kmh, predict(model, swapped, s.commands_deg)), 0.01);
}

TEST(DdcController, SendsTheFirstOptimizedCommandWithinTheLimits) {
  DdcController controller(make_model(1), ddc_params());
  const std::vector<double> target{8.0};
  const double u = controller.step(context(0.0, target));
  const DdcController::Solution& s = controller.last_solution();
  EXPECT_EQ(u, s.commands_deg.front());
  for (double c : s.commands_deg) {
    EXPECT_GE(c, optimizer_params().u_min_deg);
    EXPECT_LE(c, optimizer_params().u_max_deg);
  }
}

TEST(DdcController, MatchesTheOptimizerDrivenDirectlyTickAfterTick) {
  const ddcnet::Model model = make_model(2);
  DdcController controller(model, ddc_params());
  ddcnet::DdcOptimizer optimizer(model, optimizer_params());
  const std::vector<double> target{5.0};
  for (int k = 0; k < 4; ++k) {
    control::ControlState state = kState;
    state.speed_kmh += 0.3 * k;
    const double u = controller.step(context(k * kPeriodS, target, state));
    const std::vector<double> raw{state.speed_kmh, state.accel_mps2, state.ankle_deg,
                                  state.ankle_vel_dps};
    const ddcnet::DdcOptimizer::Solution direct = optimizer.solve(raw, target);
    EXPECT_EQ(u, direct.commands_deg[0]) << "tick " << k;
    EXPECT_EQ(controller.last_solution().loss, direct.loss) << "tick " << k;
  }
}

TEST(DdcController, AnEnsembleOfOneIsTheSingleModelBitForBit) {
  const ddcnet::Model model = make_model(2);
  DdcController single(model, ddc_params());
  DdcController ensemble(ddcnet::Ensemble(model), ddc_params());
  EXPECT_EQ(ensemble.ensemble_size(), 1);
  const std::vector<double> target{5.0};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(single.step(context(k * kPeriodS, target)), ensemble.step(context(k * kPeriodS, target)));
    EXPECT_EQ(single.last_solution().loss, ensemble.last_solution().loss);
  }
}

TEST(DdcController, AnEnsemblePredictsTheMeanOfItsMembers) {
  const ddcnet::Model a = make_model(3), b = make_model(4);
  DdcController controller(ddcnet::Ensemble(std::vector<ddcnet::Model>{a, b}), ddc_params());
  EXPECT_EQ(controller.ensemble_size(), 2);
  controller.step(context(0.0, {8.0}));
  const DdcController::Solution& s = controller.last_solution();
  const std::vector<double> state{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg, kState.ankle_vel_dps};
  const std::vector<double> pa = predict(a, state, s.commands_deg), pb = predict(b, state, s.commands_deg);
  std::vector<double> mean(pa.size());
  for (std::size_t i = 0; i < mean.size(); ++i) mean[i] = 0.5 * (pa[i] + pb[i]);
  EXPECT_LT(max_abs_difference(s.predicted_kmh, mean), kPredictionToleranceKmh);
  EXPECT_GT(max_abs_difference(pa, pb), 0.01) << "the members differ, so the mean is a real test";
}

TEST(DdcController, HoldsTheLastTargetOfAProfileShorterThanTheHorizon) {
  const ddcnet::Model model = make_model(3);
  DdcController controller(model, ddc_params());
  ddcnet::DdcOptimizer optimizer(model, optimizer_params());
  const std::vector<double> profile{4.0, 6.0};
  controller.step(context(0.0, profile));
  const std::vector<double> raw{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                kState.ankle_vel_dps};
  const std::vector<double> held{4.0, 6.0, 6.0, 6.0, 6.0};
  const ddcnet::DdcOptimizer::Solution direct = optimizer.solve(raw, held);
  EXPECT_EQ(controller.last_solution().loss, direct.loss);
  EXPECT_EQ(controller.last_solution().commands_deg,
            std::vector<double>(direct.commands_deg.begin(), direct.commands_deg.end()));
}

TEST(DdcController, CutsAProfileLongerThanTheHorizon) {
  const ddcnet::Model model = make_model(3);
  DdcController controller(model, ddc_params());
  ddcnet::DdcOptimizer optimizer(model, optimizer_params());
  const std::vector<double> profile{4.0, 5.0, 6.0, 7.0, 8.0, 30.0, 30.0};
  controller.step(context(0.0, profile));
  const std::vector<double> raw{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                kState.ankle_vel_dps};
  const std::vector<double> first_n(profile.begin(), profile.begin() + kHorizon);
  EXPECT_EQ(controller.last_solution().loss, optimizer.solve(raw, first_n).loss);
}

TEST(DdcController, LossIsTrackingErrorAgainstTheProfilePlusSmoothness) {
  // Recomputes L from the reported sequence and predictions: the profile the optimizer used
  // must be the one passed, element for element.
  DdcController controller(make_model(4), ddc_params());
  const std::vector<double> profile{3.0, 4.0, 5.0, 6.0, 7.0};
  controller.step(context(0.0, profile));
  const DdcController::Solution& s = controller.last_solution();
  double tracking = 0;
  for (int k = 0; k < kHorizon; ++k) tracking += std::pow(s.predicted_kmh[k] - profile[k], 2);
  tracking /= kHorizon;
  double smooth = 0;
  const double rad = M_PI / 180.0;
  for (int k = 0; k + 1 < kHorizon; ++k) {
    smooth += std::pow((s.commands_deg[k + 1] - s.commands_deg[k]) * rad, 2);
  }
  smooth /= kHorizon - 1;
  const double expected = tracking + optimizer_params().alpha * smooth;
  EXPECT_NEAR(s.loss, expected, 1e-3 * std::max(1.0, expected));
}

TEST(DdcController, AReferenceTimeConstantTracksATrajectoryFromTheMeasuredSpeed) {
  // r_k = v* + (v_t − v*) e^{−(k+1) dt / τ}, and the optimizer is driven with exactly it.
  const ddcnet::Model model = make_model(4);
  ddc::controller::DdcParams params = ddc_params();
  params.reference_time_constant_s = 1.0;
  DdcController controller(model, params);
  controller.step(context(0.0, {10.0}));
  const DdcController::Solution& s = controller.last_solution();
  ASSERT_EQ(s.reference_kmh.size(), static_cast<std::size_t>(kHorizon));
  std::vector<double> expected;
  for (int k = 0; k < kHorizon; ++k) {
    expected.push_back(10.0 + (kState.speed_kmh - 10.0) * std::exp(-(k + 1) * kPeriodS / 1.0));
    EXPECT_NEAR(s.reference_kmh[static_cast<std::size_t>(k)], expected.back(), 1e-12) << k;
  }
  ddcnet::DdcOptimizer optimizer(model, optimizer_params());
  const std::vector<double> raw{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                kState.ankle_vel_dps};
  const ddcnet::DdcOptimizer::Solution direct = optimizer.solve(raw, expected);
  EXPECT_EQ(s.commands_deg, std::vector<double>(direct.commands_deg.begin(), direct.commands_deg.end()));

  // Off (the paper): the step target itself.
  DdcController paper(model, ddc_params());
  paper.step(context(0.0, {10.0}));
  EXPECT_EQ(paper.last_solution().reference_kmh, std::vector<double>(kHorizon, 10.0));
  params.reference_time_constant_s = -1.0;
  EXPECT_THROW(DdcController(model, params), control::ControlError);
}

TEST(DdcController, HotSwapsTheModelBetweenSteps) {
  const ddcnet::Model a = make_model(5);
  const ddcnet::Model b = make_model(6);
  DdcController controller(a, ddc_params());
  ddcnet::DdcOptimizer reference(a, optimizer_params());
  const std::vector<double> target{8.0};
  const std::vector<double> raw{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                kState.ankle_vel_dps};
  controller.step(context(0.0, target));
  reference.solve(raw, target);

  controller.set_model(b);
  reference.set_model(b);
  const double u = controller.step(context(kPeriodS, target));
  const ddcnet::DdcOptimizer::Solution direct = reference.solve(raw, target);
  // The new model predicts, and the warm start from model a's solution carried over.
  const DdcController::Solution& s = controller.last_solution();
  EXPECT_LT(max_abs_difference(s.predicted_kmh, predict(b, raw, s.commands_deg)),
            kPredictionToleranceKmh);
  EXPECT_GT(max_abs_difference(s.predicted_kmh, predict(a, raw, s.commands_deg)), 0.01);
  EXPECT_EQ(u, direct.commands_deg[0]);
}

TEST(DdcController, AcceptsANewModelWithAnotherHorizon) {
  DdcController controller(make_model(5), ddc_params());
  const std::vector<double> target{8.0};
  controller.step(context(0.0, target));
  controller.set_model(make_model(6, 4, 8));
  EXPECT_EQ(controller.horizon(), 8);
  controller.step(context(kPeriodS, target));
  EXPECT_EQ(controller.last_solution().commands_deg.size(), 8u);
}

TEST(DdcController, RefusesAModelWithAnotherStateSize) {
  EXPECT_THROW(DdcController(make_model(1, 5), ddc_params()), control::ControlError);
}

TEST(DdcController, RefusesAModelWithTwoCommandsPerStep) {
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.command_dim = 2;
  shape.hidden = {4};
  ddcnet::Standardization st;
  st.state_mean = Eigen::VectorXd::Zero(4);
  st.state_std = Eigen::VectorXd::Ones(4);
  const ddcnet::Model model(shape, st, ddcnet::initial_params(shape, 1));
  EXPECT_THROW(DdcController(model, ddc_params()), control::ControlError);
}

TEST(DdcController, RefusesAWrongShapeOnHotSwapAndKeepsTheOldModel) {
  const ddcnet::Model a = make_model(5);
  DdcController controller(a, ddc_params());
  try {
    controller.set_model(make_model(6, 3));
    FAIL() << "a 3-value state model was accepted";
  } catch (const control::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("state_dim 3"), std::string::npos) << e.what();
  }
  const std::vector<double> target{8.0};
  controller.step(context(0.0, target));
  const std::vector<double> raw{kState.speed_kmh, kState.accel_mps2, kState.ankle_deg,
                                kState.ankle_vel_dps};
  const DdcController::Solution& s = controller.last_solution();
  EXPECT_LT(max_abs_difference(s.predicted_kmh, predict(a, raw, s.commands_deg)),
            kPredictionToleranceKmh);
}

TEST(DdcController, ResetMakesTheNextStepAFirstStepAgain) {
  const ddcnet::Model model = make_model(7);
  DdcController controller(model, ddc_params());
  const std::vector<double> target{8.0};
  const double first = controller.step(context(0.0, target));
  controller.step(context(kPeriodS, target));
  controller.reset();
  EXPECT_FALSE(controller.last_solution().valid);
  // Same seed restarted and no warm start: the first command repeats, and time may restart.
  EXPECT_EQ(controller.step(context(0.0, target)), first);
}

TEST(DdcController, BuildsTheRicherStateAsTheTrainerDoes) {
  // K = 2 past commands, M = 1 past speed: i_t = [v, a, θ, θ̇, u(t−1), u(t−2), v(t−1)].
  const ddcnet::StateLayout layout{2, 1};
  const ddcnet::Model model = make_model(8, layout.state_dim(), kHorizon, layout);
  DdcController controller(model, ddc_params());
  const std::vector<double> target{8.0};
  constexpr double kStartCommandDeg = 12.0;
  std::vector<double> sent;
  std::vector<double> speeds;
  for (int k = 0; k < 4; ++k) {
    control::ControlState state = kState;
    state.speed_kmh = 1.0 + k;
    control::ControlContext ctx = context(k * kPeriodS, target, state);
    ctx.last_command_deg = k == 0 ? kStartCommandDeg : sent.back();
    sent.push_back(controller.step(ctx));
    speeds.push_back(state.speed_kmh);

    // History not yet recorded: commands padded with the start command, speeds with the oldest.
    const auto past_command = [&](int back) {
      return k - back >= 0 ? sent[static_cast<std::size_t>(k - back)] : kStartCommandDeg;
    };
    const double past_speed = k >= 1 ? speeds[static_cast<std::size_t>(k - 1)] : speeds.front();
    const std::vector<double> expected{state.speed_kmh, state.accel_mps2,  state.ankle_deg,
                                       state.ankle_vel_dps, past_command(1), past_command(2),
                                       past_speed};
    const DdcController::Solution& s = controller.last_solution();
    EXPECT_LT(max_abs_difference(s.predicted_kmh, predict(model, expected, s.commands_deg)),
              kPredictionToleranceKmh)
        << "tick " << k;
  }
}

TEST(DdcController, OffsetCorrectionFiltersTheOneStepPredictionError) {
  ddc::controller::DdcParams params = ddc_params();
  params.offset_correction = true;
  params.offset.time_constant_s = 2.0;
  DdcController controller(make_model(9), params);
  const std::vector<double> target{8.0};
  controller.step(context(0.0, target));
  EXPECT_EQ(controller.last_solution().offset_kmh, 0.0) << "no prediction to compare yet";
  const double predicted_next = controller.last_solution().predicted_kmh.front();

  control::ControlState later = kState;
  later.speed_kmh = 7.25;
  controller.step(context(kPeriodS, target, later));
  // d = dt / (τ + dt) · (v − ŝ): the first-order filter's first step from 0.
  const double expected = kPeriodS / (2.0 + kPeriodS) * (later.speed_kmh - predicted_next);
  EXPECT_NEAR(controller.last_solution().offset_kmh, expected, 1e-9);
  EXPECT_NE(expected, 0.0);
}

TEST(DdcController, PerStepOffsetDrivesTheOptimizerWithOneOffsetPerStep) {
  // The controller must hand the optimizer the estimator's per-step offsets, element for
  // element: replay the same ticks with an estimator and optimizer of our own.
  const ddcnet::Model model = make_model(9);
  ddc::controller::DdcParams params = ddc_params();
  params.offset_correction = true;
  params.offset.per_step = true;
  DdcController controller(model, params);
  ddcnet::DdcOptimizer optimizer(model, optimizer_params());
  ddcnet::OffsetEstimator estimator(params.offset);
  const double target = 8.0;
  for (int tick = 0; tick < 4; ++tick) {
    control::ControlState state = kState;
    state.speed_kmh = 6.5 + 0.4 * tick;
    controller.step(context(tick * kPeriodS, {target}, state));
    estimator.update(state.speed_kmh, target, kPeriodS);
    const std::vector<double> raw{state.speed_kmh, state.accel_mps2, state.ankle_deg,
                                  state.ankle_vel_dps};
    const std::span<const double> offsets = estimator.offsets_kmh();
    EXPECT_EQ(offsets.size(), tick == 0 ? 0u : static_cast<std::size_t>(kHorizon));
    const ddcnet::DdcOptimizer::Solution direct =
        optimizer.solve(raw, std::span(&target, 1), offsets);
    estimator.record_prediction(direct.predicted_kmh);
    EXPECT_EQ(controller.last_solution().loss, direct.loss) << "tick " << tick;
    EXPECT_EQ(controller.last_solution().offset_kmh, estimator.offset_kmh()) << "tick " << tick;
  }
  EXPECT_NE(estimator.offsets_kmh()[0], estimator.offsets_kmh()[kHorizon - 1]);  // per step
}

TEST(DdcController, OffsetIsZeroWhenCorrectionIsOff) {
  DdcController controller(make_model(9), ddc_params());
  const std::vector<double> target{8.0};
  controller.step(context(0.0, target));
  control::ControlState later = kState;
  later.speed_kmh = 7.25;
  controller.step(context(kPeriodS, target, later));
  EXPECT_EQ(controller.last_solution().offset_kmh, 0.0);
}

TEST(DdcController, RejectsBadInput) {
  DdcController controller(make_model(1), ddc_params());
  const std::vector<double> target{8.0};
  const std::vector<double> empty;
  const std::vector<double> nan_target{std::nan("")};
  control::ControlState bad = kState;
  bad.accel_mps2 = std::nan("");
  EXPECT_THROW(controller.step(context(0.0, empty)), control::ControlError);
  EXPECT_THROW(controller.step(context(0.0, nan_target)), control::ControlError);
  EXPECT_THROW(controller.step(context(0.0, target, bad)), control::ControlError);
  controller.step(context(1.0, target));
  EXPECT_THROW(controller.step(context(1.0, target)), control::ControlError);  // time must increase
}

}  // namespace
