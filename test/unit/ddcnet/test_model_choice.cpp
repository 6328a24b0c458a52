// Model choice beyond the paper: delta outputs (s − v_t) and ensembles of networks.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/folded_network.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kHorizon = 30;
constexpr std::array<double, 4> kState = {3.0, 0.1, 12.0, 0.5};

// s_k = gain · u_k + offset + state_weight · v_t; a delta model drops the v_t term (it adds
// v_t back itself), so the two describe the same plant.
Model linear_with_speed(double gain, double offset, double state_weight, OutputMode mode) {
  NetworkShape shape;
  shape.horizon = kHorizon;
  shape.hidden = {};
  shape.output_mode = mode;
  LayerParams layer;
  layer.weight = Eigen::MatrixXd::Zero(shape.output_size(), shape.input_size());
  for (int k = 0; k < kHorizon; ++k) {
    layer.weight(k, 0) = state_weight;
    layer.weight(k, shape.state_dim + k) = gain;
  }
  layer.bias = Eigen::VectorXd::Constant(shape.output_size(), offset);
  return Model(shape, test::identity_standardization(shape), {layer});
}

Eigen::VectorXd commands_ramp() {
  Eigen::VectorXd u(kHorizon);
  for (int k = 0; k < kHorizon; ++k) u(k) = 10.0 + k;
  return u;
}

TEST(DeltaModel, PredictsTheSameAbsoluteSpeedsAsTheEquivalentAbsoluteModel) {
  const Model absolute = linear_with_speed(0.5, 1.0, 1.0, OutputMode::kAbsolute);
  const Model delta = linear_with_speed(0.5, 1.0, 0.0, OutputMode::kDelta);
  const Eigen::VectorXd u = commands_ramp();
  const std::vector<double> a = absolute.predict(kState, std::span(u.data(), kHorizon));
  const std::vector<double> d = delta.predict(kState, std::span(u.data(), kHorizon));
  for (int k = 0; k < kHorizon; ++k) {
    EXPECT_DOUBLE_EQ(d[static_cast<std::size_t>(k)], kState[0] + 0.5 * u(k) + 1.0);
    EXPECT_DOUBLE_EQ(d[static_cast<std::size_t>(k)], a[static_cast<std::size_t>(k)]);
  }
  // The optimizer (folded network, float) sees the same model: same sequence, same prediction.
  DdcOptimizer from_absolute(absolute, OptimizerParams{});
  DdcOptimizer from_delta(delta, OptimizerParams{});
  const double target = 12.0;
  for (int i = 0; i < 5; ++i) {
    const auto sa = from_absolute.solve(kState, std::span(&target, 1));
    const auto sd = from_delta.solve(kState, std::span(&target, 1));
    for (int k = 0; k < kHorizon; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      EXPECT_NEAR(sd.commands_deg[kk], sa.commands_deg[kk], 1e-3);
      EXPECT_NEAR(sd.predicted_kmh[kk], sa.predicted_kmh[kk], 1e-3);
    }
  }
}

// Central differences of the folded delta network's outputs (sum weighted by dy) against its
// input gradient, including the velocity input the add-back feeds.
TEST(DeltaModel, FoldedInputGradientMatchesCentralDifferences) {
  NetworkShape shape;
  shape.horizon = 4;
  shape.hidden = {6, 5};
  shape.output_mode = OutputMode::kDelta;
  const Model model = test::random_model(shape, 41);
  FoldedNetwork<double> net(model, 1);
  Eigen::MatrixXd x = Eigen::MatrixXd::Constant(shape.input_size(), 1, 0.0);
  for (int i = 0; i < shape.input_size(); ++i) x(i) = 0.3 * i - 1.0 + (i >= 4 ? 20.0 : 0.0);
  Eigen::MatrixXd dy(shape.output_size(), 1);
  dy << 0.7, -0.2, 1.1, 0.4;
  net.forward(x, 1);
  net.backward_input(dy, 1);
  const Eigen::VectorXd analytic = net.input_gradient().col(0);
  constexpr double kStep = 1e-5;
  for (int i = 0; i < shape.input_size(); ++i) {
    Eigen::MatrixXd plus = x, minus = x;
    plus(i) += kStep;
    minus(i) -= kStep;
    net.forward(plus, 1);
    const double f_plus = net.output().col(0).dot(dy.col(0));
    net.forward(minus, 1);
    const double f_minus = net.output().col(0).dot(dy.col(0));
    EXPECT_NEAR(analytic(i), (f_plus - f_minus) / (2 * kStep), 1e-7) << "input " << i;
  }
  // And the folded network agrees with the model's own (unfolded) prediction.
  net.forward(x, 1);
  const Eigen::MatrixXd expected = model.predict(x);
  EXPECT_LE((net.output().col(0) - expected.col(0)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(DeltaModel, TrainsOnSpeedChangesAndPredictsAbsoluteSpeeds) {
  const std::vector<StreamRow> stream = test::synthetic_stream(400, 8);
  NetworkShape shape;
  shape.output_mode = OutputMode::kDelta;
  const Windows w = make_windows(stream, shape);
  const Eigen::MatrixXd changes = network_targets(shape, w.inputs, w.targets);
  EXPECT_DOUBLE_EQ(changes(3, 7), w.targets(3, 7) - w.inputs(0, 7));
  const TrainResult r = train(stream, shape, TrainOptions{});
  // The standardization is that of the changes, whose mean is near 0 (the speeds' is ~10).
  EXPECT_LT(std::abs(r.model.standardization().output_mean), 1.0);
  const Eigen::MatrixXd predicted = r.model.predict(w.inputs);
  const Eigen::Index n_test = r.test_windows;
  const double rmse =
      std::sqrt((predicted.rightCols(n_test) - w.targets.rightCols(n_test)).squaredNorm() /
                static_cast<double>(n_test * kHorizon));
  RecordProperty("delta_test_rmse_kmh", std::to_string(rmse));
  EXPECT_LT(rmse, 1.5);  // absolute speeds (~0–20 km/h), not changes: the add-back works
  // The held-out loss training reported (float, standardized changes) is this error.
  EXPECT_NEAR(rmse, std::sqrt(r.best_test_loss) * r.model.standardization().output_std,
              1e-3 * rmse);
}

TEST(Ensemble, MeanOfIdenticalMembersEqualsOneMember) {
  const Model model = test::random_model(NetworkShape{}, 51);
  const Ensemble three({model, model, model});
  const Eigen::VectorXd u = commands_ramp();
  const std::vector<double> one = model.predict(kState, std::span(u.data(), kHorizon));
  const std::vector<double> mean = three.predict(kState, std::span(u.data(), kHorizon));
  for (int k = 0; k < kHorizon; ++k)
    EXPECT_NEAR(mean[static_cast<std::size_t>(k)], one[static_cast<std::size_t>(k)], 1e-12);

  DdcOptimizer single(model, OptimizerParams{});
  DdcOptimizer triple(three, OptimizerParams{});
  EXPECT_EQ(triple.ensemble_size(), 3);
  const double target = 9.0;
  for (int i = 0; i < 3; ++i) {
    const auto a = single.solve(kState, std::span(&target, 1));
    const auto b = triple.solve(kState, std::span(&target, 1));
    for (int k = 0; k < kHorizon; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      EXPECT_NEAR(b.commands_deg[kk], a.commands_deg[kk], 1e-2) << i << " " << k;
      EXPECT_NEAR(b.predicted_kmh[kk], a.predicted_kmh[kk], 1e-2);
    }
  }
}

// Members s = 0.5 u and s = 1.5 u average to s = u, the model of the optimizer test
// SmoothnessTermGivesTheKnownRegularizedOptimum: the ensemble must reach that optimum. A loss
// on one member, or the sum of the members' gradients (twice the mean), would not — the
// smoothness term's weight relative to the tracking gradient sets where the optimum lies.
TEST(Ensemble, OptimizerFollowsTheGradientOfTheMeanPrediction) {
  OptimizerParams p;
  p.alpha = 3000;
  const Ensemble pair(
      {test::linear_model(kHorizon, 0.5, 0.0), test::linear_model(kHorizon, 1.5, 0.0)});
  DdcOptimizer optimizer(pair, p);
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
  // The optimum if the tracking gradient were doubled (sum instead of mean): visibly different.
  const Eigen::MatrixXd h_sum =
      2 * Eigen::MatrixXd::Identity(kHorizon, kHorizon) / kHorizon + w * d.transpose() * d;
  const Eigen::VectorXd wrong = h_sum.ldlt().solve(2 * target / kHorizon);
  ASSERT_GT((optimum - wrong).cwiseAbs().maxCoeff(), 1.0);

  DdcOptimizer::Solution s{};
  for (int i = 0; i < 20; ++i) s = optimizer.solve(kState, std::span(target.data(), kHorizon));
  for (int k = 0; k < kHorizon; ++k)
    EXPECT_NEAR(s.commands_deg[static_cast<std::size_t>(k)], optimum(k), 0.3) << k;
  // predicted_kmh is the members' mean, 0.5 u + 1.5 u over 2 = u.
  EXPECT_NEAR(s.predicted_kmh[3], s.commands_deg[3], 1e-4);
}

TEST(Ensemble, RejectsNoMembersAndMismatchedShapes) {
  const auto error = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const ModelError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(error([] { Ensemble(std::vector<Model>{}); }),
            "ensemble: needs at least one member, got 0");
  EXPECT_EQ(error([] {
              Ensemble({test::linear_model(kHorizon, 1, 0), test::linear_model(10, 1, 0)});
            }),
            "ensemble: member 1 has another shape than member 0 (horizon, sizes, state layout "
            "and output mode must all match)");
}

TEST(Ensemble, TrainsMembersWithSuccessiveSeeds) {
  TrainOptions options;
  options.seed = 10;
  options.epochs = 3;
  int reports = 0;
  const std::vector<TrainResult> results =
      train_ensemble(test::synthetic_stream(200, 9), NetworkShape{}, options, 3,
                     [&](int, const EpochReport&) { ++reports; });
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(reports, 9);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(results[i].model.metadata().seed, 10 + i);
  EXPECT_FALSE(results[0].model == results[1].model);
  options.seed = 11;
  EXPECT_TRUE(train(test::synthetic_stream(200, 9), NetworkShape{}, options).model ==
              results[1].model);
  EXPECT_EQ(make_ensemble(results).size(), 3);
}

}  // namespace
}  // namespace ddc::ddcnet
