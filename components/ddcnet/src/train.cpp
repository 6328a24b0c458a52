#include "ddc/ddcnet/train.hpp"

#include <cmath>
#include <limits>
#include <numeric>

#include "random.hpp"

namespace ddc::ddcnet {
namespace {

// Training runs in float: 1.7× faster than double (bench_ddcnet BM_Train, 19 vs 33 ms CPU)
// and the same held-out RMSE to 5 digits (5 seeds); the gradient checks run Network<double>.
using TrainScalar = float;

constexpr double kAdamBeta1 = 0.9;
constexpr double kAdamBeta2 = 0.999;
constexpr double kAdamEpsilon = 1e-8;
// Below this a statistic is treated as constant and gets std 1 (the input then carries no
// information, and dividing by ~0 would blow the standardized values up).
constexpr double kMinStd = 1e-9;

void validate_options(const TrainOptions& o) {
  if (o.epochs < 1)
    throw TrainError("train: epochs = " + std::to_string(o.epochs) + ": must be >= 1");
  if (o.batch_size < 2) {
    throw TrainError("train: batch_size = " + std::to_string(o.batch_size) +
                     ": must be >= 2 (batch norm needs two samples)");
  }
  if (!(o.learning_rate > 0) || !std::isfinite(o.learning_rate)) {
    throw TrainError("train: learning_rate = " + std::to_string(o.learning_rate) + ": must be > 0");
  }
  if (!(o.test_fraction > 0 && o.test_fraction < 1)) {
    throw TrainError("train: test_fraction = " + std::to_string(o.test_fraction) +
                     ": must be in (0, 1)");
  }
}

double usable_std(double variance) {
  const double std = std::sqrt(std::max(variance, 0.0));
  return std > kMinStd ? std : 1.0;
}

Standardization fit_standardization(const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& targets,
                                    int state_dim) {
  Standardization s;
  const Eigen::MatrixXd state = inputs.topRows(state_dim);
  s.state_mean = state.rowwise().mean();
  s.state_std.resize(state_dim);
  for (int r = 0; r < state_dim; ++r) {
    s.state_std(r) = usable_std((state.row(r).array() - s.state_mean(r)).square().mean());
  }
  const Eigen::MatrixXd commands = inputs.bottomRows(inputs.rows() - state_dim);
  s.command_mean = commands.mean();
  s.command_std = usable_std((commands.array() - s.command_mean).square().mean());
  s.output_mean = targets.mean();
  s.output_std = usable_std((targets.array() - s.output_mean).square().mean());
  return s;
}

/// Adam state for one network, moments shaped like its parameters.
template <typename Scalar>
class Adam {
 public:
  using Net = Network<Scalar>;
  Adam(const Net& net, double learning_rate) : learning_rate_(learning_rate) {
    for (const auto& layer : net.layers()) {
      m_.push_back(Moments::zero_like(layer));
      v_.push_back(Moments::zero_like(layer));
    }
  }

  void step(Net& net) {
    ++t_;
    const double c1 = 1 - std::pow(kAdamBeta1, t_);
    const double c2 = 1 - std::pow(kAdamBeta2, t_);
    const auto& g = net.gradient();
    for (std::size_t l = 0; l < net.layers().size(); ++l) {
      auto& layer = net.layers()[l];
      update(layer.weight, g.weight[l], m_[l].weight, v_[l].weight, c1, c2);
      update(layer.bias, g.bias[l], m_[l].bias, v_[l].bias, c1, c2);
      if (layer.batch_norm()) update(layer.gamma, g.gamma[l], m_[l].gamma, v_[l].gamma, c1, c2);
    }
  }

 private:
  struct Moments {
    typename Net::Matrix weight;
    typename Net::Vector bias, gamma;
    static Moments zero_like(const typename Net::Layer& layer) {
      return {Net::Matrix::Zero(layer.weight.rows(), layer.weight.cols()),
              Net::Vector::Zero(layer.bias.size()), Net::Vector::Zero(layer.gamma.size())};
    }
  };

  // PyTorch's form: p −= lr/c1 · m / (√v/√c2 + ε), m and v the biased moment estimates.
  template <typename Param, typename Grad>
  void update(Param& p, const Grad& g, Param& m, Param& v, double c1, double c2) const {
    const auto b1 = static_cast<Scalar>(kAdamBeta1);
    const auto b2 = static_cast<Scalar>(kAdamBeta2);
    const auto step = static_cast<Scalar>(learning_rate_ / c1);
    const auto inv_sqrt_c2 = static_cast<Scalar>(1 / std::sqrt(c2));
    const auto eps = static_cast<Scalar>(kAdamEpsilon);
    m.array() = b1 * m.array() + (1 - b1) * g.array();
    v.array() = b2 * v.array() + (1 - b2) * g.array().square();
    p.array() -= step * m.array() / (v.array().sqrt() * inv_sqrt_c2 + eps);
  }

  double learning_rate_;
  int t_ = 0;
  std::vector<Moments> m_, v_;
};

template <typename Scalar>
TrainResult train_impl(const Windows& windows, const NetworkShape& shape,
                       const TrainOptions& options,
                       const std::function<void(const EpochReport&)>& progress) {
  using Net = Network<Scalar>;
  using Matrix = typename Net::Matrix;

  const auto total = static_cast<int>(windows.inputs.cols());
  const int n_test = std::max(1, static_cast<int>(std::lround(total * options.test_fraction)));
  const int n_train = total - n_test;
  if (n_train < 2) {
    throw TrainError("train: " + std::to_string(total) + " windows leave " +
                     std::to_string(n_train) + " for training after holding out " +
                     std::to_string(n_test) + " as test; need >= 2");
  }

  // What the network outputs: the speeds, or for a delta model their change from v_t.
  const Eigen::MatrixXd targets = network_targets(shape, windows.inputs, windows.targets);
  // Statistics from the training windows only; the tail is the test set.
  const Standardization standardization = fit_standardization(
      windows.inputs.leftCols(n_train), targets.leftCols(n_train), shape.state_dim);
  // The initial model: its standardization maps the windows, its layers start the training.
  const Model scaler(shape, standardization, initial_params(shape, options.seed));
  const Matrix x_all = scaler.standardize_inputs(windows.inputs).cast<Scalar>();
  const Matrix y_all = scaler.standardize_outputs(targets).cast<Scalar>();
  const Matrix x_test = x_all.rightCols(n_test);
  const Matrix y_test = y_all.rightCols(n_test);

  Net net(scaler.layers());
  Adam<Scalar> adam(net, options.learning_rate);
  // One generator for initialization (above, from the seed) and one for shuffling, so changing
  // the epoch count does not change the initial weights.
  SplitMix64 shuffle_rng(options.seed ^ 0x5DEECE66DULL);

  std::vector<int> order(static_cast<std::size_t>(n_train));
  std::iota(order.begin(), order.end(), 0);
  Matrix x_batch, y_batch, dy;

  TrainResult result{scaler, {}, 0, std::numeric_limits<double>::infinity(), n_train, n_test};
  std::vector<LayerParams> best_params = scaler.layers();
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    for (std::size_t i = order.size() - 1; i > 0; --i) {  // Fisher–Yates
      std::swap(order[i], order[shuffle_rng.below(i + 1)]);
    }
    double loss_sum = 0;
    int loss_samples = 0;
    for (int start = 0; start < n_train; start += options.batch_size) {
      const int m = std::min(options.batch_size, n_train - start);
      if (m < 2) continue;  // batch norm cannot normalize a single sample
      x_batch.resize(x_all.rows(), m);
      y_batch.resize(y_all.rows(), m);
      for (int j = 0; j < m; ++j) {
        x_batch.col(j) = x_all.col(order[static_cast<std::size_t>(start + j)]);
        y_batch.col(j) = y_all.col(order[static_cast<std::size_t>(start + j)]);
      }
      const Matrix& y = net.forward(x_batch, Mode::kTrain);
      dy = y - y_batch;
      loss_sum += static_cast<double>(dy.squaredNorm()) / static_cast<double>(y.rows());
      loss_samples += m;
      // L = mean((y − t)²) over out × m entries → dL/dy = 2 (y − t) / (out · m)
      dy *= static_cast<Scalar>(2.0 / static_cast<double>(dy.size()));
      net.backward(dy);
      adam.step(net);
    }
    const Matrix& y_pred = net.forward(x_test, Mode::kEval);
    const double test_loss =
        static_cast<double>((y_pred - y_test).squaredNorm()) / static_cast<double>(y_test.size());
    const bool best = test_loss < result.best_test_loss;
    if (best) {
      result.best_test_loss = test_loss;
      result.best_epoch = epoch;
      best_params = net.params();
    }
    const EpochReport report{epoch, loss_sum / std::max(loss_samples, 1), test_loss, best};
    result.epochs.push_back(report);
    if (progress) progress(report);
  }
  if (result.best_epoch == 0) {
    throw TrainError("train: the test loss was never finite (diverged); try a lower learning_rate");
  }
  TrainingMetadata metadata{options.dataset_id,
                            options.seed,
                            options.epochs,
                            result.best_epoch,
                            result.best_test_loss,
                            n_train,
                            n_test,
                            options.batch_size,
                            options.learning_rate,
                            options.created_utc};
  result.model = Model(shape, standardization, std::move(best_params), std::move(metadata));
  return result;
}

}  // namespace

Windows make_windows(const std::vector<StreamRow>& stream, const NetworkShape& shape) {
  shape.validate();
  const StateLayout& layout = shape.state_layout;
  if (shape.state_dim != layout.state_dim() || shape.command_dim != 1 || shape.output_dim != 1) {
    throw TrainError(
        "make_windows: the stream holds state_dim " + std::to_string(layout.state_dim()) +
        ", command_dim 1, output_dim 1; shape has " + std::to_string(shape.state_dim) + ", " +
        std::to_string(shape.command_dim) + ", " + std::to_string(shape.output_dim));
  }
  const auto rows = static_cast<int>(stream.size());
  const int n = shape.horizon;
  // Windows whose history would reach before row 0 are skipped: padding them would teach the
  // network a start-up history the plant never had.
  const int first = layout.history_ticks();
  if (rows < first + n + 1) {
    throw TrainError("make_windows: " + std::to_string(rows) + " stream rows, need at least " +
                     std::to_string(first + n + 1) + " for one window of horizon " +
                     std::to_string(n) +
                     (first > 0 ? " after " + std::to_string(first) + " rows of history" : ""));
  }
  const int count = rows - n - first;
  const int k_commands = layout.past_commands;
  const auto row = [&stream](int r) -> const StreamRow& {
    return stream[static_cast<std::size_t>(r)];
  };
  Windows w{Eigen::MatrixXd(shape.input_size(), count),
            Eigen::MatrixXd(shape.output_size(), count)};
  for (int c = 0; c < count; ++c) {
    const int t = first + c;
    auto x = w.inputs.col(c);
    x.head(kMeasuredStateDim) << row(t).velocity_kmh, row(t).acceleration_mps2,
        row(t).joint_angle_deg, row(t).joint_velocity_dps;
    for (int j = 1; j <= k_commands; ++j) x(kMeasuredStateDim + j - 1) = row(t - j).command_deg;
    for (int j = 1; j <= layout.past_speeds; ++j)
      x(kMeasuredStateDim + k_commands + j - 1) = row(t - j).velocity_kmh;
    for (int k = 0; k < n; ++k) {
      x(shape.state_dim + k) = row(t + k).command_deg;  // u_{t+1+k}
      w.targets(k, c) = row(t + k + 1).velocity_kmh;    // s_{t+1+k}
    }
  }
  return w;
}

TrainResult train(const std::vector<StreamRow>& stream, const NetworkShape& shape,
                  const TrainOptions& options,
                  const std::function<void(const EpochReport&)>& progress) {
  validate_options(options);
  return train(make_windows(stream, shape), shape, options, progress);
}

TrainResult train(const Windows& windows, const NetworkShape& shape, const TrainOptions& options,
                  const std::function<void(const EpochReport&)>& progress) {
  validate_options(options);
  shape.validate();
  if (windows.inputs.rows() != shape.input_size() ||
      windows.targets.rows() != shape.output_size() ||
      windows.inputs.cols() != windows.targets.cols()) {
    throw TrainError("train: windows are " + std::to_string(windows.inputs.rows()) + " x " +
                     std::to_string(windows.inputs.cols()) + " inputs and " +
                     std::to_string(windows.targets.rows()) + " x " +
                     std::to_string(windows.targets.cols()) + " targets; shape needs " +
                     std::to_string(shape.input_size()) + " and " +
                     std::to_string(shape.output_size()) + " rows and equal columns");
  }
  if (!windows.inputs.allFinite() || !windows.targets.allFinite()) {
    throw TrainError("train: windows hold a NaN or infinite value");
  }
  return train_impl<TrainScalar>(windows, shape, options, progress);
}

}  // namespace ddc::ddcnet
