#include "ddc/ddcnet/model.hpp"

#include <cmath>
#include <utility>

namespace ddc::ddcnet {
namespace {

bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && (a.array() == b.array()).all();
}

void check_std(double value, const std::string& name) {
  if (!(std::isfinite(value) && value > 0)) {
    throw ModelError("standardization " + name + " = " + std::to_string(value) + ": must be > 0");
  }
}

}  // namespace

bool Standardization::operator==(const Standardization& other) const {
  return same(state_mean, other.state_mean) && same(state_std, other.state_std) &&
         command_mean == other.command_mean && command_std == other.command_std &&
         output_mean == other.output_mean && output_std == other.output_std;
}

Model::Model(NetworkShape shape, Standardization standardization, std::vector<LayerParams> layers,
             TrainingMetadata metadata)
    : shape_(std::move(shape)),
      standardization_(std::move(standardization)),
      layers_(std::move(layers)),
      metadata_(std::move(metadata)) {
  validate_params(shape_, layers_);
  const Standardization& s = standardization_;
  if (s.state_mean.size() != shape_.state_dim || s.state_std.size() != shape_.state_dim) {
    throw ModelError("standardization has " + std::to_string(s.state_mean.size()) + "/" +
                     std::to_string(s.state_std.size()) + " state means/stds, shape needs " +
                     std::to_string(shape_.state_dim));
  }
  if (!s.state_mean.allFinite() || !std::isfinite(s.command_mean) ||
      !std::isfinite(s.output_mean)) {
    throw ModelError("standardization holds a NaN or infinite mean");
  }
  for (int i = 0; i < shape_.state_dim; ++i)
    check_std(s.state_std(i), "state_std[" + std::to_string(i) + "]");
  check_std(s.command_std, "command_std");
  check_std(s.output_std, "output_std");
}

Eigen::MatrixXd Model::standardize_inputs(const Eigen::MatrixXd& raw) const {
  if (raw.rows() != shape_.input_size()) {
    throw ModelError("inputs have " + std::to_string(raw.rows()) + " rows, model needs " +
                     std::to_string(shape_.input_size()));
  }
  const Standardization& s = standardization_;
  Eigen::MatrixXd out(raw.rows(), raw.cols());
  const int n_state = shape_.state_dim;
  out.topRows(n_state) =
      (raw.topRows(n_state).colwise() - s.state_mean).array().colwise() / s.state_std.array();
  out.bottomRows(raw.rows() - n_state) =
      (raw.bottomRows(raw.rows() - n_state).array() - s.command_mean) / s.command_std;
  return out;
}

Eigen::MatrixXd Model::standardize_outputs(const Eigen::MatrixXd& raw) const {
  if (raw.rows() != shape_.output_size()) {
    throw ModelError("outputs have " + std::to_string(raw.rows()) + " rows, model needs " +
                     std::to_string(shape_.output_size()));
  }
  return ((raw.array() - standardization_.output_mean) / standardization_.output_std).matrix();
}

Eigen::MatrixXd Model::predict(const Eigen::MatrixXd& inputs) const {
  Network<double> network(layers_);
  const Eigen::MatrixXd x = standardize_inputs(inputs);
  const Eigen::MatrixXd& y = network.forward(x, Mode::kEval);
  Eigen::MatrixXd out =
      ((y.array() * standardization_.output_std) + standardization_.output_mean).matrix();
  if (shape_.output_mode == OutputMode::kDelta) out.rowwise() += inputs.row(0);
  return out;
}

Eigen::MatrixXd network_targets(const NetworkShape& shape, const Eigen::MatrixXd& inputs,
                                const Eigen::MatrixXd& speeds_kmh) {
  if (shape.output_mode != OutputMode::kDelta) return speeds_kmh;
  if (inputs.cols() != speeds_kmh.cols() || inputs.rows() < 1) {
    throw ModelError("network_targets: " + std::to_string(inputs.cols()) + " input and " +
                     std::to_string(speeds_kmh.cols()) + " target columns; must be equal");
  }
  return speeds_kmh.rowwise() - inputs.row(0);
}

std::vector<double> Model::predict(std::span<const double> state,
                                   std::span<const double> commands_deg) const {
  if (std::ssize(state) != shape_.state_dim ||
      std::ssize(commands_deg) != shape_.horizon * shape_.command_dim) {
    throw ModelError("predict: got " + std::to_string(state.size()) + " state and " +
                     std::to_string(commands_deg.size()) + " command values, model needs " +
                     std::to_string(shape_.state_dim) + " and " +
                     std::to_string(shape_.horizon * shape_.command_dim));
  }
  Eigen::MatrixXd x(shape_.input_size(), 1);
  for (std::size_t i = 0; i < state.size(); ++i) x(static_cast<Eigen::Index>(i)) = state[i];
  for (std::size_t i = 0; i < commands_deg.size(); ++i) {
    x(shape_.state_dim + static_cast<Eigen::Index>(i)) = commands_deg[i];
  }
  const Eigen::MatrixXd y = predict(x);
  return std::vector<double>(y.data(), y.data() + y.size());
}

bool Model::operator==(const Model& other) const {
  return shape_ == other.shape_ && standardization_ == other.standardization_ &&
         layers_ == other.layers_ && metadata_ == other.metadata_;
}

}  // namespace ddc::ddcnet
