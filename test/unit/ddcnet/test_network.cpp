// Gradient checks of the network and the folded network against central differences (double),
// and folded vs unfolded batch norm.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <sstream>

#include "ddc/ddcnet/folded_network.hpp"
#include "ddc/ddcnet/network.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

using Net = Network<double>;
using Matrix = Eigen::MatrixXd;

constexpr double kStep = 1e-5;  // central-difference step
constexpr double kMaxRelativeError = 1e-6;
constexpr int kBatch = 6;

NetworkShape small_shape() {
  NetworkShape shape;
  shape.horizon = 3;
  shape.state_dim = 2;
  shape.hidden = {5, 4};
  return shape;
}

Matrix random_matrix(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = u(rng);
  return m;
}

// L = Σ R ⊙ y, so dL/dy = R: every output gets a different weight.
double weighted_sum(Net& net, const Matrix& x, const Matrix& r, Mode mode) {
  return net.forward(x, mode).cwiseProduct(r).sum();
}

double max_abs_diff(const Matrix& a, const Matrix& b) { return (a - b).cwiseAbs().maxCoeff(); }

// Relative error ‖a − n‖ / max(‖a‖, ‖n‖) of an analytic vs numeric gradient.
double relative_error(const Matrix& analytic, const Matrix& numeric) {
  const double scale = std::max(analytic.norm(), numeric.norm());
  return scale == 0 ? 0 : (analytic - numeric).norm() / scale;
}

// Central differences of `loss` with respect to every entry of `param`.
template <typename Param>
Matrix numeric_gradient(Param& param, const std::function<double()>& loss) {
  Matrix g(param.rows(), param.cols());
  for (Eigen::Index i = 0; i < param.size(); ++i) {
    const double saved = param(i);
    param(i) = saved + kStep;
    const double plus = loss();
    param(i) = saved - kStep;
    const double minus = loss();
    param(i) = saved;
    g(i) = (plus - minus) / (2 * kStep);
  }
  return g;
}

Net random_net(std::uint64_t seed) {
  const Model model = test::random_model(small_shape(), seed);
  return Net(model.layers());
}

void check_gradients(Mode mode) {
  Net net = random_net(11);
  Matrix x = random_matrix(small_shape().input_size(), kBatch, 12);
  const Matrix r = random_matrix(small_shape().output_size(), kBatch, 13);

  weighted_sum(net, x, r, mode);
  net.backward(r);
  const Net::Gradient analytic = net.gradient();
  const Matrix analytic_input = net.input_gradient();
  const auto loss = [&] { return weighted_sum(net, x, r, mode); };
  double worst = 0;
  const auto check = [&](const Matrix& a, const Matrix& n) {
    const double error = relative_error(a, n);
    worst = std::max(worst, error);
    return error;
  };

  for (std::size_t l = 0; l < net.layers().size(); ++l) {
    auto& layer = net.layers()[l];
    const Matrix dw = numeric_gradient(layer.weight, loss);
    EXPECT_LE(check(analytic.weight[l], dw), kMaxRelativeError) << "weight of layer " << l;
    const Matrix db = numeric_gradient(layer.bias, loss);
    EXPECT_LE(check(analytic.bias[l], db), kMaxRelativeError) << "bias of layer " << l;
    EXPECT_GT(analytic.bias[l].norm(), 1e-3)
        << "bias gradient of layer " << l << " is trivially zero";
    if (layer.batch_norm()) {
      const Matrix dg = numeric_gradient(layer.gamma, loss);
      EXPECT_LE(check(analytic.gamma[l], dg), kMaxRelativeError) << "gamma of layer " << l;
    }
  }
  const Matrix dx = numeric_gradient(x, loss);
  EXPECT_LE(check(analytic_input, dx), kMaxRelativeError) << "input";
  EXPECT_GT(analytic_input.norm(), 1e-3);
  std::ostringstream text;
  text << worst;
  ::testing::Test::RecordProperty("worst_relative_error", text.str());
}

TEST(Network, GradientsMatchCentralDifferencesInTrainingMode) { check_gradients(Mode::kTrain); }

TEST(Network, GradientsMatchCentralDifferencesInEvaluationMode) { check_gradients(Mode::kEval); }

TEST(Network, TrainingModeNormalizesWithBatchStatistics) {
  Net net = random_net(21);
  const Matrix x = random_matrix(small_shape().input_size(), kBatch, 22);
  // Shifting every sample by the same input offset changes eval outputs but, through batch
  // norm on the first layer, not training outputs.
  Matrix shifted = x;
  shifted.colwise() += Eigen::VectorXd::Constant(x.rows(), 0.7);
  const Matrix train_a = net.forward(x, Mode::kTrain);
  const Matrix train_b = net.forward(shifted, Mode::kTrain);
  EXPECT_LE(max_abs_diff(train_a, train_b), 1e-12);
  const Matrix eval_a = net.forward(x, Mode::kEval);
  const Matrix eval_b = net.forward(shifted, Mode::kEval);
  EXPECT_GT(max_abs_diff(eval_a, eval_b), 1e-3);
}

TEST(Network, TrainingModeUpdatesRunningStatisticsWithMomentum) {
  Net net = random_net(31);
  const Matrix x = random_matrix(small_shape().input_size(), kBatch, 32);
  const Eigen::VectorXd mean_before = net.layers()[0].running_mean;
  const Eigen::VectorXd var_before = net.layers()[0].running_var;
  net.forward(x, Mode::kTrain);
  const Matrix z = net.layers()[0].weight * x;
  const Eigen::VectorXd batch_mean = z.rowwise().mean();
  const Eigen::VectorXd unbiased_var =
      (z.colwise() - batch_mean).array().square().rowwise().sum() / (kBatch - 1);
  const Eigen::VectorXd expected_mean = 0.9 * mean_before + 0.1 * batch_mean;
  const Eigen::VectorXd expected_var = 0.9 * var_before + 0.1 * unbiased_var;
  EXPECT_LE((net.layers()[0].running_mean - expected_mean).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((net.layers()[0].running_var - expected_var).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Network, RejectsTrainingBatchOfOneSample) {
  Net net = random_net(41);
  const Matrix x = random_matrix(small_shape().input_size(), 1, 42);
  EXPECT_THROW(net.forward(x, Mode::kTrain), ModelError);
}

TEST(FoldedNetwork, MatchesUnfoldedBatchNormAndStandardization) {
  const NetworkShape shape;  // the paper's sizes
  const Model model = test::random_model(shape, 51);
  const Matrix raw = 10 * random_matrix(shape.input_size(), 7, 52).array() + 20;
  const Matrix expected = model.predict(raw);  // standardize, unfolded BN, de-standardize

  FoldedNetwork<double> folded(model, 7);
  folded.forward(raw, 7);
  EXPECT_LE(max_abs_diff(folded.output().leftCols(7), expected), 1e-11);

  FoldedNetwork<float> folded_float(model, 7);
  folded_float.forward(raw.cast<float>(), 7);
  EXPECT_LE(max_abs_diff(folded_float.output().leftCols(7).cast<double>(), expected), 1e-3);
}

TEST(FoldedNetwork, InputGradientMatchesCentralDifferences) {
  const Model model = test::random_model(small_shape(), 61);
  FoldedNetwork<double> net(model, kBatch);
  Matrix x = 5 * random_matrix(small_shape().input_size(), kBatch, 62);
  const Matrix r = random_matrix(small_shape().output_size(), kBatch, 63);
  const auto loss = [&] {
    net.forward(x, kBatch);
    return net.output().cwiseProduct(r).sum();
  };
  loss();
  net.backward_input(r, kBatch);
  const Matrix analytic = net.input_gradient();
  EXPECT_LE(relative_error(analytic, numeric_gradient(x, loss)), kMaxRelativeError);
  EXPECT_GT(analytic.norm(), 1e-3);
}

TEST(FoldedNetwork, EvaluatesOnlyTheRequestedColumns) {
  const Model model = test::random_model(small_shape(), 71);
  FoldedNetwork<double> net(model, 4);
  const Matrix x = random_matrix(small_shape().input_size(), 4, 72);
  net.forward(x, 4);
  const Matrix all = net.output();
  net.forward(x, 2);
  EXPECT_EQ(net.output().leftCols(2), all.leftCols(2));
  EXPECT_THROW(net.forward(x, 5), ModelError);
}

}  // namespace
}  // namespace ddc::ddcnet
