#pragma once
/// @file The DDC-Net multilayer perceptron: fully connected layers, batch normalization and a
/// sigmoid on every layer but the last, with forward and backward passes (gradients with
/// respect to the parameters and to the inputs). Templated on the scalar so gradient checks
/// run in double while training runs in float.
///
/// Conventions: `W: out × in`, one sample per column, so a batch of m samples is an
/// `in × m` matrix. A hidden layer computes
///   z = W x,  x̂ = (z − μ) / √(σ² + ε),  h = γ ⊙ x̂ + b,  a = sigmoid(h),
/// where (μ, σ²) are the batch statistics in training mode and the running statistics in
/// evaluation mode; b is the batch norm shift (a separate linear bias would be redundant).
/// The last layer computes y = W x + b.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "ddc/ddcnet/error.hpp"

namespace ddc::ddcnet {

/// The paper's initial state: (velocity_kmh, acceleration_mps2, joint_angle_deg,
/// joint_velocity_dps) measured at tick t.
inline constexpr int kMeasuredStateDim = 4;

/// A richer initial state (DESIGN §5 "Beyond the paper"): the motor's delay and torque ramp
/// make the four measured values non-Markov, so i_t may also carry recent history. With K past
/// commands and M past speeds, i_t (state_dim = 4 + K + M) is laid out newest first:
///   [v_t, a_t, θ_t, θ̇_t,  u_sent(t−1), …, u_sent(t−K),  v_{t−1}, …, v_{t−M}],
/// where u_sent(r) is the command sent at tick r (the command_deg of stream row r, = u_{r+1})
/// and v_r the velocity measured at tick r. Defaults (0, 0) are the paper's state.
struct StateLayout {
  int past_commands = 0;  ///< K ≥ 0: commands sent at ticks t−1 … t−K [deg]
  int past_speeds = 0;    ///< M ≥ 0: velocities measured at ticks t−1 … t−M [km/h]

  /// 4 + K + M, the state_dim a network with this layout has.
  int state_dim() const { return kMeasuredStateDim + past_commands + past_speeds; }
  /// Ticks of history a window needs before its tick t: max(K, M).
  int history_ticks() const { return past_commands > past_speeds ? past_commands : past_speeds; }
  bool empty() const { return past_commands == 0 && past_speeds == 0; }
  bool operator==(const StateLayout&) const = default;
};

/// What the network's outputs mean.
enum class OutputMode : std::uint8_t {
  kAbsolute = 0,  ///< s_{t+k} [km/h] (the paper)
  kDelta = 1,     ///< s_{t+k} − v_t [km/h]; predictions add v_t (state[0]) back
};

/// Sizes of the network. Input = state_dim + horizon·command_dim, laid out as
/// [i_t (state_dim), u_{t+1} (command_dim), …, u_{t+N}]; output = horizon·output_dim, laid out
/// as [s_{t+1} (output_dim), …, s_{t+N}].
struct NetworkShape {
  int horizon = 30;     ///< N, prediction horizon [control ticks]
  int state_dim = 4;    ///< N_i: (velocity, acceleration, ankle angle, ankle velocity) + history
  int command_dim = 1;  ///< N_u: ankle pitch target
  int output_dim = 1;   ///< N_s: car velocity
  std::vector<int> hidden = {80, 50, 20};  ///< hidden layer widths (each: linear, BN, sigmoid)
  /// History in i_t; when not empty, state_dim must be state_layout.state_dim().
  StateLayout state_layout = {};
  /// kDelta needs output_dim = 1 (the output is the velocity, state[0]).
  OutputMode output_mode = OutputMode::kAbsolute;

  int input_size() const { return state_dim + horizon * command_dim; }
  int output_size() const { return horizon * output_dim; }
  /// Throws ModelError naming the first size that is not ≥ 1, a negative history count, a
  /// state_dim that does not match a non-empty state_layout, or kDelta with output_dim ≠ 1.
  void validate() const;
  bool operator==(const NetworkShape&) const = default;
};

/// Batch norm ε (as in PyTorch); part of the evaluation maths, so fixed by the file version.
inline constexpr double kBatchNormEpsilon = 1e-5;
/// Weight of the newest batch in the running statistics (as in PyTorch).
inline constexpr double kBatchNormMomentum = 0.1;

/// Parameters of one layer in double precision, the model file's representation.
struct LayerParams {
  Eigen::MatrixXd weight;        ///< out × in
  Eigen::VectorXd bias;          ///< out; the batch norm shift on hidden layers
  Eigen::VectorXd gamma;         ///< out batch norm scales; empty on the last layer
  Eigen::VectorXd running_mean;  ///< out; empty on the last layer
  Eigen::VectorXd running_var;   ///< out; empty on the last layer
  bool batch_norm() const { return gamma.size() > 0; }
  bool operator==(const LayerParams& other) const;
};

/// Whether a forward pass normalizes with batch statistics (and updates the running ones) or
/// with the running statistics.
enum class Mode { kTrain, kEval };

template <typename Scalar>
class Network {
 public:
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  struct Layer {
    Matrix weight;                            // out × in
    Vector bias;                              // out
    Vector gamma, running_mean, running_var;  // out, hidden layers only
    bool batch_norm() const { return gamma.size() > 0; }
  };
  /// Gradients of the loss with respect to each layer's trainable parameters.
  struct Gradient {
    std::vector<Matrix> weight;  // [l]: out × in
    std::vector<Vector> bias;    // [l]: out
    std::vector<Vector> gamma;   // [l]: out (empty on the last layer)
  };

  /// Converts `params` to Scalar. Throws ModelError if consecutive layers do not chain or a
  /// layer's vectors do not fit its weight (batch norm on every layer but the last).
  explicit Network(const std::vector<LayerParams>& params);

  /// Parameters converted back to double.
  std::vector<LayerParams> params() const;
  std::vector<Layer>& layers() { return layers_; }
  const std::vector<Layer>& layers() const { return layers_; }
  int input_size() const { return static_cast<int>(layers_.front().weight.cols()); }
  int output_size() const { return static_cast<int>(layers_.back().weight.rows()); }

  /// x: in × m (standardized inputs). Returns the out × m outputs, valid until the next call.
  /// Training mode needs m ≥ 2 and updates the running statistics.
  const Matrix& forward(const Matrix& x, Mode mode);

  /// dy: out × m, dL/dy for the outputs of the last forward pass. Fills gradient() and
  /// input_gradient() (dL/dx: in × m), differentiating the mode that forward pass used.
  /// The x given to that forward pass must still exist unchanged (it is not copied).
  void backward(const Matrix& dy);

  const Gradient& gradient() const { return gradient_; }
  const Matrix& input_gradient() const { return input_gradient_; }

 private:
  struct Cache {
    Matrix normalized;           // x̂: out × m (hidden layers)
    Vector inv_std;              // 1/√(σ² + ε): out
    Matrix output;               // a (hidden) or y (last): out × m
    Matrix delta;                // dL/dz of the backward pass: out × m
    Vector row_mean, row_mean2;  // per-unit batch means: out
  };

  std::vector<Layer> layers_;
  std::vector<Cache> cache_;
  std::vector<Matrix> upstream_;   // [l]: dL/d(output of layer l), out × m
  const Matrix* input_ = nullptr;  // x of the last forward pass (the caller's matrix)
  Mode mode_ = Mode::kEval;
  Gradient gradient_;
  Matrix input_gradient_;
};

/// Builds layer parameters for `shape` with PyTorch's default initialization: weights and the
/// last bias uniform in ±1/√in, γ = 1, shifts 0, running mean 0 and variance 1.
/// Deterministic for a given seed.
std::vector<LayerParams> initial_params(const NetworkShape& shape, std::uint64_t seed);

/// Checks that `layers` fit `shape` (count, sizes, batch norm on every layer but the last,
/// finite values, running variances ≥ 0). Throws ModelError naming the layer and the size.
void validate_params(const NetworkShape& shape, const std::vector<LayerParams>& layers);

extern template class Network<float>;
extern template class Network<double>;

}  // namespace ddc::ddcnet
