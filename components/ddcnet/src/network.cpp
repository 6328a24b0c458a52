#include "ddc/ddcnet/network.hpp"

#include <cmath>
#include <random>

#include "random.hpp"

namespace ddc::ddcnet {
namespace {

bool same(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.array() == b.array()).all();
}

std::string layer_name(std::size_t l) { return "layer " + std::to_string(l); }

}  // namespace

void NetworkShape::validate() const {
  const auto positive = [](int value, const char* name) {
    if (value < 1) {
      throw ModelError(std::string("network shape: ") + name + " = " + std::to_string(value) +
                       ": must be >= 1");
    }
  };
  positive(horizon, "horizon");
  positive(state_dim, "state_dim");
  positive(command_dim, "command_dim");
  positive(output_dim, "output_dim");
  for (std::size_t i = 0; i < hidden.size(); ++i) {
    positive(hidden[i], ("hidden[" + std::to_string(i) + "]").c_str());
  }
  const auto non_negative = [](int value, const char* name) {
    if (value < 0) {
      throw ModelError(std::string("network shape: ") + name + " = " + std::to_string(value) +
                       ": must be >= 0");
    }
  };
  non_negative(state_layout.past_commands, "state_layout.past_commands");
  non_negative(state_layout.past_speeds, "state_layout.past_speeds");
  if (!state_layout.empty() && state_dim != state_layout.state_dim()) {
    throw ModelError("network shape: state_dim = " + std::to_string(state_dim) + ": must be " +
                     std::to_string(state_layout.state_dim()) + " (" +
                     std::to_string(kMeasuredStateDim) + " measured + " +
                     std::to_string(state_layout.past_commands) + " past commands + " +
                     std::to_string(state_layout.past_speeds) + " past speeds)");
  }
  if (output_mode != OutputMode::kAbsolute && output_mode != OutputMode::kDelta) {
    throw ModelError("network shape: output_mode = " +
                     std::to_string(static_cast<int>(output_mode)) + ": must be 0 or 1");
  }
  if (output_mode == OutputMode::kDelta && output_dim != 1) {
    throw ModelError("network shape: output_mode delta needs output_dim = 1, got " +
                     std::to_string(output_dim));
  }
}

bool LayerParams::operator==(const LayerParams& other) const {
  return same(weight, other.weight) && same(bias, other.bias) && same(gamma, other.gamma) &&
         same(running_mean, other.running_mean) && same(running_var, other.running_var);
}

void validate_params(const NetworkShape& shape, const std::vector<LayerParams>& layers) {
  shape.validate();
  if (layers.size() != shape.hidden.size() + 1) {
    throw ModelError("network has " + std::to_string(layers.size()) + " layers, shape needs " +
                     std::to_string(shape.hidden.size() + 1));
  }
  int in = shape.input_size();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const LayerParams& p = layers[l];
    const bool last = l + 1 == layers.size();
    const int out = last ? shape.output_size() : shape.hidden[l];
    if (p.weight.rows() != out || p.weight.cols() != in) {
      throw ModelError(layer_name(l) + " weight is " + std::to_string(p.weight.rows()) + " x " +
                       std::to_string(p.weight.cols()) + ", shape needs " + std::to_string(out) +
                       " x " + std::to_string(in));
    }
    if (p.bias.size() != out) {
      throw ModelError(layer_name(l) + " bias has " + std::to_string(p.bias.size()) +
                       " entries, shape needs " + std::to_string(out));
    }
    const Eigen::Index bn_size = last ? 0 : out;
    if (p.gamma.size() != bn_size || p.running_mean.size() != bn_size ||
        p.running_var.size() != bn_size) {
      throw ModelError(
          layer_name(l) + " batch norm vectors have sizes " + std::to_string(p.gamma.size()) + "/" +
          std::to_string(p.running_mean.size()) + "/" + std::to_string(p.running_var.size()) +
          ", shape needs " + std::to_string(bn_size) +
          (last ? " (no batch norm on the last layer)" : ""));
    }
    const bool finite = p.weight.allFinite() && p.bias.allFinite() && p.gamma.allFinite() &&
                        p.running_mean.allFinite() && p.running_var.allFinite();
    if (!finite) throw ModelError(layer_name(l) + " holds a NaN or infinite parameter");
    if (bn_size > 0 && p.running_var.minCoeff() < 0) {
      throw ModelError(layer_name(l) + " running variance " +
                       std::to_string(p.running_var.minCoeff()) + ": must be >= 0");
    }
    in = out;
  }
}

std::vector<LayerParams> initial_params(const NetworkShape& shape, std::uint64_t seed) {
  shape.validate();
  SplitMix64 rng(seed);
  std::vector<LayerParams> layers;
  int in = shape.input_size();
  for (std::size_t l = 0; l <= shape.hidden.size(); ++l) {
    const bool last = l == shape.hidden.size();
    const int out = last ? shape.output_size() : shape.hidden[l];
    const double bound = 1.0 / std::sqrt(static_cast<double>(in));
    LayerParams p;
    p.weight.resize(out, in);
    for (Eigen::Index i = 0; i < p.weight.size(); ++i) p.weight(i) = rng.uniform(-bound, bound);
    p.bias = Eigen::VectorXd::Zero(out);
    if (last) {
      for (Eigen::Index i = 0; i < out; ++i) p.bias(i) = rng.uniform(-bound, bound);
    } else {
      p.gamma = Eigen::VectorXd::Ones(out);
      p.running_mean = Eigen::VectorXd::Zero(out);
      p.running_var = Eigen::VectorXd::Ones(out);
    }
    layers.push_back(std::move(p));
    in = out;
  }
  return layers;
}

template <typename Scalar>
Network<Scalar>::Network(const std::vector<LayerParams>& params) {
  if (params.empty()) throw ModelError("network needs at least one layer");
  // The chain of sizes (Model validates the rest against its shape).
  for (std::size_t l = 0; l < params.size(); ++l) {
    const LayerParams& p = params[l];
    const Eigen::Index out = p.weight.rows();
    const bool last = l + 1 == params.size();
    const bool chained = l == 0 || p.weight.cols() == params[l - 1].weight.rows();
    const Eigen::Index bn = last ? 0 : out;
    if (!chained || p.bias.size() != out || p.gamma.size() != bn || p.running_mean.size() != bn ||
        p.running_var.size() != bn) {
      throw ModelError(layer_name(l) + " does not fit: weight " + std::to_string(out) + " x " +
                       std::to_string(p.weight.cols()) + ", bias " + std::to_string(p.bias.size()) +
                       ", batch norm " + std::to_string(p.gamma.size()) +
                       (last ? " (last layer: no batch norm)" : ""));
    }
  }
  for (const LayerParams& p : params) {
    Layer layer;
    layer.weight = p.weight.cast<Scalar>();
    layer.bias = p.bias.cast<Scalar>();
    layer.gamma = p.gamma.cast<Scalar>();
    layer.running_mean = p.running_mean.cast<Scalar>();
    layer.running_var = p.running_var.cast<Scalar>();
    layers_.push_back(std::move(layer));
  }
  cache_.resize(layers_.size());
  upstream_.resize(layers_.size());
  gradient_.weight.resize(layers_.size());
  gradient_.bias.resize(layers_.size());
  gradient_.gamma.resize(layers_.size());
}

template <typename Scalar>
std::vector<LayerParams> Network<Scalar>::params() const {
  std::vector<LayerParams> out;
  for (const Layer& layer : layers_) {
    out.push_back({layer.weight.template cast<double>(), layer.bias.template cast<double>(),
                   layer.gamma.template cast<double>(), layer.running_mean.template cast<double>(),
                   layer.running_var.template cast<double>()});
  }
  return out;
}

template <typename Scalar>
const typename Network<Scalar>::Matrix& Network<Scalar>::forward(const Matrix& x, Mode mode) {
  if (x.rows() != input_size()) {
    throw ModelError("network input has " + std::to_string(x.rows()) + " rows, expected " +
                     std::to_string(input_size()));
  }
  const Eigen::Index m = x.cols();
  if (mode == Mode::kTrain && m < 2) {
    throw ModelError("training-mode forward pass needs a batch of >= 2 samples, got " +
                     std::to_string(m));
  }
  input_ = &x;
  mode_ = mode;
  const Scalar eps = static_cast<Scalar>(kBatchNormEpsilon);
  const Scalar momentum = static_cast<Scalar>(kBatchNormMomentum);
  const Matrix* in = &x;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    Layer& layer = layers_[l];
    Cache& c = cache_[l];
    if (!layer.batch_norm()) {
      c.output.noalias() = layer.weight * *in;  // y = W x + b
      c.output.colwise() += layer.bias;
      in = &c.output;
      continue;
    }
    Matrix& xhat = c.normalized;
    xhat.noalias() = layer.weight * *in;  // z = W x, normalized in place below
    if (mode == Mode::kTrain) {
      c.row_mean = xhat.rowwise().mean();  // μ
      xhat.colwise() -= c.row_mean;
      c.inv_std = xhat.array().square().rowwise().mean().matrix();  // biased σ², as BN uses
      // Running variance: unbiased estimate, as in PyTorch.
      const Scalar unbias = static_cast<Scalar>(m) / static_cast<Scalar>(m - 1);
      layer.running_mean = (1 - momentum) * layer.running_mean + momentum * c.row_mean;
      layer.running_var = (1 - momentum) * layer.running_var + (momentum * unbias) * c.inv_std;
      c.inv_std = (c.inv_std.array() + eps).rsqrt().matrix();
    } else {
      xhat.colwise() -= layer.running_mean;
      c.inv_std = (layer.running_var.array() + eps).rsqrt().matrix();
    }
    xhat.array().colwise() *= c.inv_std.array();
    // a = sigmoid(γ ⊙ x̂ + b)
    c.output.resize(xhat.rows(), m);
    c.output.array() =
        (xhat.array().colwise() * layer.gamma.array()).colwise() + layer.bias.array();
    c.output.array() = (Scalar(1) + (-c.output.array()).exp()).inverse();
    in = &c.output;
  }
  return cache_.back().output;
}

template <typename Scalar>
void Network<Scalar>::backward(const Matrix& dy) {
  if (input_ == nullptr) throw ModelError("backward pass without a forward pass");
  const Eigen::Index m = input_->cols();
  if (dy.rows() != output_size() || dy.cols() != m) {
    throw ModelError("output gradient is " + std::to_string(dy.rows()) + " x " +
                     std::to_string(dy.cols()) + ", expected " + std::to_string(output_size()) +
                     " x " + std::to_string(m));
  }
  const Matrix* upstream = &dy;  // dL/d(output of layer l)
  for (std::size_t l = layers_.size(); l-- > 0;) {
    const Layer& layer = layers_[l];
    Cache& c = cache_[l];
    const Matrix& in = l == 0 ? *input_ : cache_[l - 1].output;
    const Matrix* dz = upstream;  // dL/dz with z = W x (+ b on the last layer)
    if (!layer.batch_norm()) {
      gradient_.bias[l] = dz->rowwise().sum();  // db = Σ_j dy_j
    } else {
      // dh = da ⊙ a ⊙ (1 − a)  (sigmoid)
      c.delta.resize(c.output.rows(), m);
      c.delta.array() = upstream->array() * c.output.array() * (Scalar(1) - c.output.array());
      gradient_.bias[l] = c.delta.rowwise().sum();  // db = Σ_j dh_j
      gradient_.gamma[l] =
          (c.delta.array() * c.normalized.array()).rowwise().sum();  // dγ = Σ_j dh_j ⊙ x̂_j
      c.delta.array().colwise() *= layer.gamma.array();              // dx̂ = γ ⊙ dh
      if (mode_ == Mode::kTrain) {
        // Through the batch statistics:
        //   dz = (1/σ) ⊙ (dx̂ − mean_j dx̂ − x̂ ⊙ mean_j(dx̂ ⊙ x̂)),  mean_j(dx̂ ⊙ x̂) = γ ⊙ dγ / m.
        const Scalar inv_m = Scalar(1) / static_cast<Scalar>(m);
        c.row_mean = c.delta.rowwise().mean();
        c.row_mean2 = (layer.gamma.array() * gradient_.gamma[l].array() * inv_m).matrix();
        c.delta.colwise() -= c.row_mean;
        c.delta.array() -= c.normalized.array().colwise() * c.row_mean2.array();
      }
      c.delta.array().colwise() *= c.inv_std.array();  // × 1/σ (batch σ or running σ)
      dz = &c.delta;
    }
    gradient_.weight[l].noalias() = *dz * in.transpose();  // dW = dz xᵀ
    Matrix& dx = l == 0 ? input_gradient_ : upstream_[l - 1];
    dx.noalias() = layer.weight.transpose() * *dz;  // dx = Wᵀ dz
    upstream = &dx;
  }
}

template class Network<float>;
template class Network<double>;

}  // namespace ddc::ddcnet
