#include "ddc/ddcnet/folded_network.hpp"

namespace ddc::ddcnet {

template <typename Scalar>
FoldedNetwork<Scalar>::FoldedNetwork(const Model& model, int max_batch)
    : delta_(model.shape().output_mode == OutputMode::kDelta), max_batch_(max_batch) {
  if (max_batch < 1)
    throw ModelError("folded network: max_batch = " + std::to_string(max_batch) + ": must be >= 1");
  const Standardization& st = model.standardization();
  const NetworkShape& shape = model.shape();
  const std::size_t n_layers = model.layers().size();
  for (std::size_t l = 0; l < n_layers; ++l) {
    const LayerParams& p = model.layers()[l];
    Eigen::MatrixXd w = p.weight;
    Eigen::VectorXd b = p.bias;
    if (p.batch_norm()) {
      const Eigen::VectorXd scale =
          (p.gamma.array() / (p.running_var.array() + kBatchNormEpsilon).sqrt()).matrix();
      w = scale.asDiagonal() * w;
      b = b - scale.cwiseProduct(p.running_mean);
    }
    if (l == 0) {
      Eigen::VectorXd mean(shape.input_size());
      Eigen::VectorXd std(shape.input_size());
      mean.head(shape.state_dim) = st.state_mean;
      std.head(shape.state_dim) = st.state_std;
      mean.tail(shape.input_size() - shape.state_dim).setConstant(st.command_mean);
      std.tail(shape.input_size() - shape.state_dim).setConstant(st.command_std);
      w = w * std.cwiseInverse().asDiagonal();
      b = b - w * mean;
    }
    if (l + 1 == n_layers) {
      w *= st.output_std;
      b = (b * st.output_std).array() + st.output_mean;
    }
    layers_.push_back({w.cast<Scalar>(), w.transpose().cast<Scalar>(), b.cast<Scalar>()});
    activations_.push_back(Matrix::Zero(w.rows(), max_batch));
    deltas_.push_back(Matrix::Zero(w.rows(), max_batch));
  }
  input_gradient_ = Matrix::Zero(shape.input_size(), max_batch);
}

template <typename Scalar>
void FoldedNetwork<Scalar>::forward(const Matrix& x, int cols) {
  if (x.rows() != input_size() || cols < 1 || cols > max_batch_ || x.cols() < cols) {
    throw ModelError("folded network: forward of " + std::to_string(cols) + " columns of a " +
                     std::to_string(x.rows()) + " x " + std::to_string(x.cols()) +
                     " input; expected " + std::to_string(input_size()) + " rows and 1.." +
                     std::to_string(max_batch_) + " columns");
  }
  last_cols_ = cols;
  const std::size_t n_layers = layers_.size();
  for (std::size_t l = 0; l < n_layers; ++l) {
    const Layer& layer = layers_[l];
    auto a = activations_[l].leftCols(cols);  // out × cols
    if (l == 0) {
      a.noalias() = layer.weight * x.leftCols(cols);
    } else {
      a.noalias() = layer.weight * activations_[l - 1].leftCols(cols);
    }
    a.colwise() += layer.bias;
    if (l + 1 < n_layers) a.array() = (Scalar(1) + (-a.array()).exp()).inverse();  // sigmoid
  }
  if (delta_) activations_.back().leftCols(cols).rowwise() += x.row(0).head(cols);
}

template <typename Scalar>
void FoldedNetwork<Scalar>::backward_input(const Matrix& dy, int cols) {
  if (cols != last_cols_ || dy.rows() != output_size() || dy.cols() < cols) {
    throw ModelError("folded network: backward of " + std::to_string(cols) +
                     " columns does not match the last forward pass of " +
                     std::to_string(last_cols_));
  }
  // Last layer: dz = dy. Hidden layer l: dz_l = (W_{l+1}ᵀ dz_{l+1}) ⊙ a_l ⊙ (1 − a_l).
  // Input: dx = W_0ᵀ dz_0.
  const std::size_t n_layers = layers_.size();
  deltas_.back().leftCols(cols) = dy.leftCols(cols);
  for (std::size_t l = n_layers - 1; l > 0; --l) {
    auto d = deltas_[l - 1].leftCols(cols);
    const auto a = activations_[l - 1].leftCols(cols).array();
    d.noalias() = layers_[l].transposed * deltas_[l].leftCols(cols);
    d.array() *= a * (Scalar(1) - a);
  }
  input_gradient_.leftCols(cols).noalias() =
      layers_.front().transposed * deltas_.front().leftCols(cols);
  // Delta model: y_k = f_k(x) + x_0, so dL/dx_0 gains Σ_k dL/dy_k.
  if (delta_) input_gradient_.row(0).head(cols) += dy.leftCols(cols).colwise().sum();
}

template class FoldedNetwork<float>;
template class FoldedNetwork<double>;

}  // namespace ddc::ddcnet
