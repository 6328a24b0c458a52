#pragma once
/// @file The evaluation-only network the controller runs: batch norm (running statistics) and
/// the input/output standardization folded into the linear layers, so it maps physical inputs
/// (state, commands in deg) straight to speeds in km/h. Buffers are sized once for a maximum
/// batch; forward and input-gradient passes then allocate nothing.
///
/// Folding a hidden layer, with s = γ / √(running_var + ε):
///   W' = diag(s) W,   b' = b − s ⊙ running_mean.
/// The first layer absorbs x_std = (x − mean) / std:  W' ← W' diag(1/std),  b' ← b' − W' mean.
/// The last layer absorbs y = std_out · ŷ + mean_out:  W' ← std_out W,  b' ← std_out b + mean_out.
/// A delta model (OutputMode::kDelta) adds the velocity input back: y_k += x_0 for every k.

#include <Eigen/Core>
#include <vector>

#include "ddc/ddcnet/model.hpp"

namespace ddc::ddcnet {

template <typename Scalar>
class FoldedNetwork {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// Folds `model` and sizes the buffers for batches of up to `max_batch` columns.
  FoldedNetwork(const Model& model, int max_batch);

  int input_size() const { return static_cast<int>(layers_.front().weight.cols()); }
  int output_size() const { return static_cast<int>(layers_.back().weight.rows()); }
  int max_batch() const { return max_batch_; }

  /// x: input_size × ≥cols (physical units); the first `cols` columns are evaluated.
  /// Result in output() (output_size × max_batch, first `cols` columns valid) [km/h].
  void forward(const Matrix& x, int cols);
  const Matrix& output() const { return activations_.back(); }

  /// dy: output_size × ≥cols, dL/dy for the last forward pass. Fills input_gradient()
  /// (input_size × max_batch, first `cols` columns valid) with dL/dx.
  void backward_input(const Matrix& dy, int cols);
  const Matrix& input_gradient() const { return input_gradient_; }

 private:
  struct Layer {
    Matrix weight;      // out × in
    Matrix transposed;  // in × out, Wᵀ stored column-major: the backward product packs faster
    Vector bias;        // out
  };
  std::vector<Layer> layers_;
  bool delta_ = false;               // output is s − v_t: forward adds x row 0 back
  std::vector<Matrix> activations_;  // [l]: out_l × max_batch
  std::vector<Matrix> deltas_;       // [l]: dL/dz_l, out_l × max_batch
  Matrix input_gradient_;            // in × max_batch
  int max_batch_;
  int last_cols_ = 0;
};

extern template class FoldedNetwork<float>;
extern template class FoldedNetwork<double>;

}  // namespace ddc::ddcnet
