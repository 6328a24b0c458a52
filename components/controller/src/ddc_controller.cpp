#include "ddc/controller/ddc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

namespace ddc::controller {
namespace {

void require_finite(double value, const char* what) {
  if (!std::isfinite(value)) {
    throw control::ControlError(std::string("ddc: ") + what + " = " + std::to_string(value) +
                                ": must be finite");
  }
}

std::optional<ddcnet::OffsetEstimator> make_offset(const DdcParams& params) {
  if (!params.offset_correction) return std::nullopt;
  return ddcnet::OffsetEstimator(params.offset);
}

std::optional<TrustGate> make_trust(const DdcParams& params) {
  if (!params.trust.enabled) return std::nullopt;
  return TrustGate(params.trust, params.optimizer.u_min_deg, params.optimizer.u_max_deg);
}

}  // namespace

void AdaptParams::validate() const {
  const auto fail = [](const std::string& name, double value, const std::string& rule) {
    throw control::ControlError("ddc.adapt." + name + " = " + std::to_string(value) + ": must be " + rule);
  };
  if (!(period_s > 0) || !std::isfinite(period_s)) fail("period_s", period_s, "> 0");
  if (!(holdout_s > 0) || !std::isfinite(holdout_s)) fail("holdout_s", holdout_s, "> 0");
  if (!(window_s > holdout_s) || !std::isfinite(window_s)) fail("window_s", window_s, "> holdout_s");
  if (min_known_steps < 1) fail("min_known_steps", min_known_steps, ">= 1");
  if (min_windows < 1) fail("min_windows", min_windows, ">= 1");
  try {
    options.validate();
  } catch (const std::exception& e) {
    throw control::ControlError(std::string("ddc.") + e.what());
  }
}

const ddcnet::Ensemble& DdcController::checked(const ddcnet::Ensemble& model, std::string_view what) {
  const ddcnet::NetworkShape& shape = model.shape();
  const int expected_state = shape.state_layout.state_dim();
  if (shape.state_dim != expected_state || shape.command_dim != 1 || shape.output_dim != 1) {
    throw control::ControlError(
        "ddc: " + std::string(what) + " has state_dim " + std::to_string(shape.state_dim) +
        ", command_dim " + std::to_string(shape.command_dim) + ", output_dim " +
        std::to_string(shape.output_dim) + ": the controller needs " +
        std::to_string(expected_state) + ", 1 and 1 (speed, acceleration, ankle angle, ankle " +
        "velocity and " + std::to_string(shape.state_layout.past_commands) + " past commands, " +
        std::to_string(shape.state_layout.past_speeds) + " past speeds → ankle command → speed)");
  }
  return model;
}

DdcController::DdcController(const ddcnet::Model& model, const DdcParams& params)
    : DdcController(ddcnet::Ensemble(model), params) {}

DdcController::DdcController(const ddcnet::Ensemble& model, const DdcParams& params)
    : model_(checked(model, "model")),
      base_model_(model_),
      params_(params),
      optimizer_(model_, params_.optimizer),
      history_(model_.shape().state_layout),
      offset_(make_offset(params_)),
      trust_(make_trust(params_)),
      target_buffer_(static_cast<std::size_t>(horizon())) {
  const double tau = params_.reference_time_constant_s;
  if (!std::isfinite(tau) || tau < 0) {
    throw control::ControlError("ddc.reference_time_constant_s = " + std::to_string(tau) +
                                ": must be >= 0 (0 = the paper's step target)");
  }
  if (params_.adapt.enabled) {
    params_.adapt.validate();
    if (params_.adapt.min_known_steps > horizon()) {
      throw control::ControlError("ddc.adapt.min_known_steps = " + std::to_string(params_.adapt.min_known_steps) +
                                  ": must be <= the model's horizon " + std::to_string(horizon()));
    }
  }
  solution_.commands_deg.reserve(static_cast<std::size_t>(horizon()));
  solution_.predicted_kmh.reserve(static_cast<std::size_t>(horizon()));
  solution_.reference_kmh.reserve(static_cast<std::size_t>(horizon()));
}

void DdcController::reset() {
  model_ = base_model_;
  rows_.clear();
  last_adapt_s_.reset();
  adaptation_ = {};
  optimizer_ = ddcnet::DdcOptimizer(model_, params_.optimizer);
  history_.reset();
  if (offset_) offset_->reset();
  if (trust_) trust_->reset();
  ticks_.reset();
  solution_.commands_deg.clear();
  solution_.predicted_kmh.clear();
  solution_.reference_kmh.clear();
  solution_.offset_kmh = 0;
  solution_.loss = 0;
  solution_.valid = false;
  solution_.spread_kmh.clear();
  solution_.trust = {};
  solution_.optimizer_command_deg = 0;
}

void DdcController::set_model(const ddcnet::Model& model) { set_model(ddcnet::Ensemble(model)); }

void DdcController::set_model(const ddcnet::Ensemble& model) {
  if (params_.adapt.enabled && params_.adapt.min_known_steps > model.shape().horizon) {
    throw control::ControlError("new model: horizon " + std::to_string(model.shape().horizon) +
                                " < ddc.adapt.min_known_steps = " + std::to_string(params_.adapt.min_known_steps));
  }
  optimizer_.set_model(checked(model, "new model"));
  const bool same_layout = model.shape().state_layout == model_.shape().state_layout;
  model_ = model;
  base_model_ = model;
  rows_.clear();  // the rows' windows belong to the old model's layout
  if (!same_layout) history_ = ddcnet::StateHistory(model_.shape().state_layout);
  if (trust_) trust_->model_changed();
  target_buffer_.resize(static_cast<std::size_t>(horizon()));
}

std::span<const double> DdcController::target_profile(std::span<const double> target_kmh,
                                                      double speed_kmh) {
  if (target_kmh.empty()) throw control::ControlError("ddc: target_kmh is empty");
  for (double target : target_kmh) require_finite(target, "target_kmh");
  const std::size_t n = target_buffer_.size();
  const double tau = params_.reference_time_constant_s;
  if (tau <= 0) {
    if (target_kmh.size() == 1 || target_kmh.size() == n) return target_kmh;
    if (target_kmh.size() > n) return target_kmh.first(n);
  }
  // A profile ending before the horizon: the last target holds beyond it.
  for (std::size_t k = 0; k < n; ++k) {
    target_buffer_[k] = target_kmh[std::min(k, target_kmh.size() - 1)];
  }
  if (tau > 0) {
    // r_k = v*_k + (v_t − v*_k) e^{−(k+1) dt / τ}: from the measured speed towards the target.
    const double decay = std::exp(-params_.nominal_period_s / tau);
    double remaining = 1.0;
    for (std::size_t k = 0; k < n; ++k) {
      remaining *= decay;
      target_buffer_[k] += (speed_kmh - target_buffer_[k]) * remaining;
    }
  }
  return target_buffer_;
}

double DdcController::step(const control::ControlContext& ctx) {
  const control::ControlState& s = ctx.state;
  require_finite(s.speed_kmh, "speed_kmh");
  require_finite(s.accel_mps2, "accel_mps2");
  require_finite(s.ankle_deg, "ankle_deg");
  require_finite(s.ankle_vel_dps, "ankle_vel_dps");
  require_finite(ctx.last_command_deg, "last_command_deg");
  const std::span<const double> target = target_profile(ctx.target_kmh, s.speed_kmh);
  const bool first_tick = ticks_.first_tick();
  const double dt_s = ticks_.advance(ctx.time_s, params_.nominal_period_s);
  // History before the first tick: the command the foot started from.
  if (first_tick) history_.reset(ctx.last_command_deg);

  // The order DDC-Net was trained on (stream CSV columns, DESIGN §5), then the history.
  ddcnet::StreamRow row;
  row.time_s = ctx.time_s;
  row.velocity_kmh = s.speed_kmh;
  row.acceleration_mps2 = s.accel_mps2;
  row.joint_angle_deg = s.ankle_deg;
  row.joint_velocity_dps = s.ankle_vel_dps;
  row.target_kmh = ctx.target_kmh.front();
  const std::span<const double> state = history_.state(row);

  double offset_kmh = 0;
  if (offset_) offset_kmh = offset_->update(s.speed_kmh, ctx.target_kmh.front(), dt_s);
  // One value, or one per horizon step (per_step; none before the first recorded prediction).
  std::span<const double> offset = offset_ ? offset_->offsets_kmh() : std::span<const double>();
  if (!offset.empty() && offset.size() != 1 && std::ssize(offset) != horizon()) offset = {};
  const ddcnet::DdcOptimizer::Solution solved = optimizer_.solve(state, target, offset);
  if (offset_) offset_->record_prediction(solved.predicted_kmh);

  solution_.commands_deg.assign(solved.commands_deg.begin(), solved.commands_deg.end());
  solution_.predicted_kmh.assign(solved.predicted_kmh.begin(), solved.predicted_kmh.end());
  solution_.reference_kmh.resize(static_cast<std::size_t>(horizon()));
  for (std::size_t k = 0; k < solution_.reference_kmh.size(); ++k) {
    solution_.reference_kmh[k] = target[target.size() == 1 ? 0 : k];
  }
  solution_.offset_kmh = offset_kmh;
  solution_.loss = solved.loss;
  solution_.valid = true;
  solution_.spread_kmh.assign(solved.spread_kmh.begin(), solved.spread_kmh.end());
  solution_.optimizer_command_deg = solution_.commands_deg.front();

  row.command_deg = solution_.commands_deg.front();
  if (trust_) {
    // What the loss believed: the prediction plus the offset it added.
    in_loss_buffer_.resize(solved.predicted_kmh.size());
    for (std::size_t k = 0; k < in_loss_buffer_.size(); ++k) {
      const double d = offset.empty() ? 0.0 : offset[offset.size() == 1 ? 0 : k];
      in_loss_buffer_[k] = solved.predicted_kmh[k] + d;
    }
    solution_.trust = trust_->step(model_, s.speed_kmh, ctx.target_kmh.front(), dt_s, row.command_deg,
                                   solved.spread_kmh, in_loss_buffer_, ctx.last_command_deg);
    row.command_deg = solution_.trust.command_deg;
    // While the fallback acts, the optimizer plans from the command actually sent, so its
    // plan stays one the car follows and the way back to full DDC is bumpless.
    if (solution_.trust.fallback_weight > 0) {
      in_loss_buffer_.assign(in_loss_buffer_.size(), row.command_deg);
      optimizer_.set_warm_start(in_loss_buffer_);
    }
  }
  history_.push(row);
  if (params_.adapt.enabled) {
    // A pause (a tick much later than the period) breaks the rows' time grid: start anew.
    if (!first_tick && dt_s > 1.5 * params_.nominal_period_s) rows_.clear();
    rows_.push_back(row);
    adapt_if_due(ctx.time_s);
  }
  return row.command_deg;
}

void DdcController::adapt_if_due(double time_s) {
  const AdaptParams& a = params_.adapt;
  const double period = params_.nominal_period_s;
  const auto keep = static_cast<std::size_t>(std::llround(a.window_s / period));
  if (rows_.size() > keep) rows_.erase(rows_.begin(), rows_.end() - static_cast<std::ptrdiff_t>(keep));
  if (!last_adapt_s_) last_adapt_s_ = time_s;
  if (time_s - *last_adapt_s_ < a.period_s - 1e-9) return;
  last_adapt_s_ = time_s;
  const int rows = static_cast<int>(rows_.size());
  const int holdout_rows = static_cast<int>(std::llround(a.holdout_s / period));
  const int split = rows - holdout_rows;
  const ddcnet::NetworkShape& shape = model_.shape();
  const int min_known = a.min_known_steps;
  if (split <= shape.state_layout.history_ticks()) {
    ++adaptation_.skipped;
    return;
  }
  // Training: windows before the split, targets before it; held out: windows from the split on.
  const ddcnet::MaskedWindows train = ddcnet::make_masked_windows(rows_, shape, 0, split, split, min_known);
  const ddcnet::MaskedWindows holdout = ddcnet::make_masked_windows(rows_, shape, split, rows, rows, min_known);
  if (train.windows() < a.min_windows || holdout.windows() < a.min_windows) {
    ++adaptation_.skipped;
    return;
  }
  const ddcnet::AdaptResult result = ddcnet::adapt(model_, train, holdout, a.options);
  ++adaptation_.attempts;
  adaptation_.last = result.reason;
  if (!result.accepted) return;
  ++adaptation_.accepted;
  optimizer_.set_model(result.model);  // same shape: the warm start is kept
  model_ = result.model;
  if (trust_) trust_->model_changed();
}

}  // namespace ddc::controller
