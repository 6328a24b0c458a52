#include "ddc/ddcnet/adapt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

#include "ddc/ddcnet/error.hpp"
#include "ddc/ddcnet/network.hpp"

namespace ddc::ddcnet {
namespace {

std::string number(double value) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

/// Halvings of a step that does not lower the training loss before the update stops.
constexpr int kBacktracks = 4;

void check_fits(const Ensemble& model, const MaskedWindows& w, const char* what) {
  const NetworkShape& shape = model.shape();
  if (w.windows() == 0) throw TrainError(std::string("adapt: no ") + what + " windows");
  if (w.inputs.rows() != shape.input_size() || w.targets.rows() != shape.output_size() ||
      w.mask.rows() != w.targets.rows() || w.targets.cols() != w.inputs.cols() || w.mask.cols() != w.inputs.cols()) {
    throw TrainError(std::string("adapt: ") + what + " windows have " + std::to_string(w.inputs.rows()) +
                     " input and " + std::to_string(w.targets.rows()) + " target rows; the model needs " +
                     std::to_string(shape.input_size()) + " and " + std::to_string(shape.output_size()));
  }
}

}  // namespace

void AdaptOptions::validate() const {
  if (steps < 1) throw TrainError("adapt.steps = " + std::to_string(steps) + ": must be >= 1");
  if (!(learning_rate > 0) || !std::isfinite(learning_rate)) {
    throw TrainError("adapt.learning_rate = " + number(learning_rate) + ": must be > 0");
  }
  if (!(max_step_norm > 0) || !std::isfinite(max_step_norm)) {
    throw TrainError("adapt.max_step_norm = " + number(max_step_norm) + ": must be > 0");
  }
  if (!(margin >= 0 && margin < 1)) throw TrainError("adapt.margin = " + number(margin) + ": must be in [0, 1)");
}

MaskedWindows make_masked_windows(std::span<const StreamRow> rows, const NetworkShape& shape, int first_t,
                                  int end_t, int target_limit, int min_known) {
  shape.validate();
  const StateLayout& layout = shape.state_layout;
  if (shape.state_dim != layout.state_dim() || shape.command_dim != 1 || shape.output_dim != 1) {
    throw TrainError("make_masked_windows: the rows hold state_dim " + std::to_string(layout.state_dim()) +
                     ", command_dim 1, output_dim 1; shape has " + std::to_string(shape.state_dim) + ", " +
                     std::to_string(shape.command_dim) + ", " + std::to_string(shape.output_dim));
  }
  const auto count_rows = static_cast<int>(rows.size());
  const int n = shape.horizon;
  const int k_commands = layout.past_commands;
  first_t = std::max(first_t, layout.history_ticks());
  end_t = std::min(end_t, count_rows);
  target_limit = std::min(target_limit, count_rows);
  std::vector<int> ticks;
  for (int t = first_t; t < end_t; ++t) {
    const int known = std::clamp(target_limit - (t + 1), 0, n);
    if (known >= std::max(min_known, 1)) ticks.push_back(t);
  }
  const auto m = static_cast<Eigen::Index>(ticks.size());
  MaskedWindows w{Eigen::MatrixXd(shape.input_size(), m), Eigen::MatrixXd::Zero(shape.output_size(), m),
                  Eigen::MatrixXd::Zero(shape.output_size(), m)};
  const auto row = [&rows](int r) -> const StreamRow& { return rows[static_cast<std::size_t>(r)]; };
  for (Eigen::Index c = 0; c < m; ++c) {
    const int t = ticks[static_cast<std::size_t>(c)];
    auto x = w.inputs.col(c);
    x.head(kMeasuredStateDim) << row(t).velocity_kmh, row(t).acceleration_mps2, row(t).joint_angle_deg,
        row(t).joint_velocity_dps;
    for (int j = 1; j <= k_commands; ++j) x(kMeasuredStateDim + j - 1) = row(t - j).command_deg;
    for (int j = 1; j <= layout.past_speeds; ++j) x(kMeasuredStateDim + k_commands + j - 1) = row(t - j).velocity_kmh;
    for (int k = 0; k < n; ++k) {
      x(shape.state_dim + k) = row(std::min(t + k, count_rows - 1)).command_deg;  // u_{t+1+k}, held
      if (t + k + 1 < target_limit) {
        w.targets(k, c) = row(t + k + 1).velocity_kmh;  // s_{t+1+k}
        w.mask(k, c) = 1.0;
      }
    }
  }
  return w;
}

double masked_mse_kmh2(const Ensemble& model, const MaskedWindows& windows) {
  const double known = windows.known();
  if (windows.windows() == 0 || known <= 0) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd error = (model.predict(windows.inputs) - windows.targets).cwiseProduct(windows.mask);
  return error.squaredNorm() / known;
}

AdaptResult adapt(const Ensemble& current, const MaskedWindows& train, const MaskedWindows& holdout,
                  const AdaptOptions& options) {
  options.validate();
  check_fits(current, train, "training");
  check_fits(current, holdout, "held-out");
  if (train.known() <= 0 || holdout.known() <= 0) throw TrainError("adapt: a window set has no known target");

  // What the members predict: the whole target, or what a structured model's ARX part leaves.
  Eigen::MatrixXd member_targets = train.targets;
  if (current.linear()) member_targets -= current.linear()->predict(train.inputs);

  std::vector<Model> adapted;
  adapted.reserve(current.members().size());
  using Net = Network<double>;
  for (const Model& member : current.members()) {
    Net net(member.layers());
    const Eigen::MatrixXd x = member.standardize_inputs(train.inputs);
    const Eigen::MatrixXd y_target =
        member.standardize_outputs(network_targets(member.shape(), train.inputs, member_targets));
    Eigen::MatrixXd dy;
    // L = Σ mask (y − t)² / Σ mask on the standardized outputs.
    const auto loss = [&](Net& n) {
      return (n.forward(x, Mode::kEval) - y_target).cwiseProduct(train.mask).squaredNorm() / train.known();
    };
    double current_loss = loss(net);
    for (int step = 0; step < options.steps; ++step) {
      // Evaluation mode: batch norm keeps its running statistics (a batch of a few seconds
      // of one operating point must not become the normalization).
      const Eigen::MatrixXd& y = net.forward(x, Mode::kEval);
      // dL/dy = 2 mask (y − t) / Σ mask
      dy = (y - y_target).cwiseProduct(train.mask) * (2.0 / train.known());
      net.backward(dy);
      const Net::Gradient g = net.gradient();
      double norm2 = 0;
      for (std::size_t l = 0; l < g.weight.size(); ++l) {
        norm2 += g.weight[l].squaredNorm() + g.bias[l].squaredNorm() + g.gamma[l].squaredNorm();
      }
      const double norm = std::sqrt(norm2);
      if (!std::isfinite(norm) || norm == 0) break;
      // Δθ = −lr g, scaled down so that ‖Δθ‖ ≤ max_step_norm; halved (up to kBacktracks
      // times) until the training loss falls, so a step never makes the fit worse.
      double scale = std::min(options.learning_rate, options.max_step_norm / norm);
      const std::vector<Net::Layer> before = net.layers();
      bool improved = false;
      for (int attempt = 0; attempt <= kBacktracks && !improved; ++attempt, scale *= 0.5) {
        std::vector<Net::Layer>& layers = net.layers();
        for (std::size_t l = 0; l < layers.size(); ++l) {
          layers[l].weight = before[l].weight - scale * g.weight[l];
          layers[l].bias = before[l].bias - scale * g.bias[l];
          if (layers[l].batch_norm()) layers[l].gamma = before[l].gamma - scale * g.gamma[l];
        }
        const double trial = loss(net);
        improved = std::isfinite(trial) && trial < current_loss;
        if (improved) current_loss = trial;
      }
      if (!improved) {
        net.layers() = before;
        break;
      }
    }
    adapted.emplace_back(member.shape(), member.standardization(), net.params(), member.metadata());
  }
  Ensemble candidate = current.linear() ? Ensemble(std::move(adapted), *current.linear()) : Ensemble(std::move(adapted));

  AdaptResult result{false, current, masked_mse_kmh2(current, holdout), masked_mse_kmh2(candidate, holdout),
                     masked_mse_kmh2(current, train), masked_mse_kmh2(candidate, train), {}};
  result.accepted = std::isfinite(result.candidate_mse_kmh2) &&
                    result.candidate_mse_kmh2 < (1.0 - options.margin) * result.current_mse_kmh2;
  result.reason = std::string(result.accepted ? "accepted" : "rejected") + ": held-out MSE " +
                  number(result.candidate_mse_kmh2) + " vs " + number(result.current_mse_kmh2) + " (km/h)^2 on " +
                  std::to_string(holdout.windows()) + " windows; training MSE " +
                  number(result.train_mse_before_kmh2) + " -> " + number(result.train_mse_after_kmh2) + " on " +
                  std::to_string(train.windows());
  if (result.accepted) result.model = std::move(candidate);
  return result;
}

}  // namespace ddc::ddcnet
