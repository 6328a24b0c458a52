#include "ddc/controller/trust_gate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "ddc/control/controller.hpp"

namespace ddc::controller {
namespace {

constexpr int kGridPoints = 51;    // coarse grid over [u_min, u_max]
constexpr int kRefinePoints = 11;  // between the two grid points that bracket the crossing
constexpr double kSlopeStepKmh = 1.0;  // central difference of c(v) at v*
constexpr double kMinSlopeDegPerKmh = 0.05;  // a model flat in c still gets a usable PI

std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void require(bool ok, const char* name, double value, const char* condition) {
  if (!ok) {
    throw control::ControlError(std::string("ddc.trust.") + name + " = " + number(value) +
                                ": must be " + condition);
  }
}

}  // namespace

void TrustParams::validate() const {
  require(std::isfinite(close_above_kmh) && close_above_kmh > 0, "close_above_kmh",
          close_above_kmh, "> 0");
  require(std::isfinite(open_below_kmh) && open_below_kmh > 0 && open_below_kmh < close_above_kmh,
          "open_below_kmh", open_below_kmh, "> 0 and < close_above_kmh");
  require(std::isfinite(blend_time_s) && blend_time_s > 0, "blend_time_s", blend_time_s, "> 0");
  require(std::isfinite(spread_weight) && spread_weight >= 0, "spread_weight", spread_weight, ">= 0");
  require(std::isfinite(residual_weight) && residual_weight >= 0, "residual_weight",
          residual_weight, ">= 0");
  require(residual_lag_ticks >= 1, "residual_lag_ticks", residual_lag_ticks, ">= 1");
  require(std::isfinite(residual_time_constant_s) && residual_time_constant_s > 0,
          "residual_time_constant_s", residual_time_constant_s, "> 0");
  require(std::isfinite(fallback_kp) && fallback_kp >= 0, "fallback_kp", fallback_kp, ">= 0");
  require(std::isfinite(fallback_ki_per_s) && fallback_ki_per_s >= 0, "fallback_ki_per_s",
          fallback_ki_per_s, ">= 0");
  require(std::isfinite(fallback_max_integral_kmh) && fallback_max_integral_kmh >= 0,
          "fallback_max_integral_kmh", fallback_max_integral_kmh, ">= 0");
}

Eigen::MatrixXd steady_state_inputs(const ddcnet::NetworkShape& shape, double speed_kmh,
                              const Eigen::VectorXd& commands_deg) {
  const ddcnet::StateLayout& layout = shape.state_layout;
  Eigen::MatrixXd x(shape.input_size(), commands_deg.size());
  for (Eigen::Index j = 0; j < commands_deg.size(); ++j) {
    const double c = commands_deg(j);
    Eigen::Index i = 0;
    x(i++, j) = speed_kmh;  // velocity
    x(i++, j) = 0.0;        // acceleration
    x(i++, j) = c;          // ankle angle: at rest it follows the command
    x(i++, j) = 0.0;        // ankle velocity
    for (int k = 0; k < layout.past_commands; ++k) x(i++, j) = c;
    for (int k = 0; k < layout.past_speeds; ++k) x(i++, j) = speed_kmh;
    while (i < shape.input_size()) x(i++, j) = c;  // the horizon's commands
  }
  return x;
}

SteadyStateInverse::SteadyStateInverse(double u_min_deg, double u_max_deg)
    : u_min_deg_(u_min_deg), u_max_deg_(u_max_deg) {}

double SteadyStateInverse::command_for(const ddcnet::Ensemble& model, double speed_kmh) const {
  const ddcnet::NetworkShape& shape = model.shape();
  const auto mismatch = [&](const Eigen::VectorXd& c) {
    const Eigen::MatrixXd s = model.predict(steady_state_inputs(shape, speed_kmh, c));
    return Eigen::VectorXd(s.row(s.rows() - 1).transpose().array() - speed_kmh);
  };
  const Eigen::VectorXd grid = Eigen::VectorXd::LinSpaced(kGridPoints, u_min_deg_, u_max_deg_);
  const Eigen::VectorXd f = mismatch(grid);
  if (f(0) >= 0) return grid(0);
  for (Eigen::Index j = 1; j < grid.size(); ++j) {
    if (f(j) < 0) continue;
    const Eigen::VectorXd fine = Eigen::VectorXd::LinSpaced(kRefinePoints, grid(j - 1), grid(j));
    const Eigen::VectorXd g = mismatch(fine);
    for (Eigen::Index i = 1; i < fine.size(); ++i) {
      if (g(i) < 0) continue;
      const double t = g(i - 1) < g(i) ? -g(i - 1) / (g(i) - g(i - 1)) : 0.0;
      return fine(i - 1) + t * (fine(i) - fine(i - 1));
    }
    return grid(j);
  }
  Eigen::Index best = 0;
  f.cwiseAbs().minCoeff(&best);
  return grid(best);
}

TrustGate::TrustGate(const TrustParams& params, double u_min_deg, double u_max_deg)
    : params_(params), u_min_deg_(u_min_deg), u_max_deg_(u_max_deg), inverse_(u_min_deg, u_max_deg) {
  params_.validate();
  ring_.assign(static_cast<std::size_t>(params_.residual_lag_ticks), 0.0);
}

void TrustGate::reset() {
  recorded_ = 0;
  residual_kmh_ = 0;
  closed_ = false;
  weight_ = 0;
  integral_kmh_ = 0;
  inverse_target_.reset();
}

double TrustGate::fallback(const ddcnet::Ensemble& model, double speed_kmh, double target_kmh,
                           double dt_s, bool just_closed, double last_command_deg) {
  if (!inverse_target_ || *inverse_target_ != target_kmh) {
    c_star_deg_ = inverse_.command_for(model, target_kmh);
    const double up = inverse_.command_for(model, target_kmh + kSlopeStepKmh);
    const double down = inverse_.command_for(model, std::max(0.0, target_kmh - kSlopeStepKmh));
    const double span = target_kmh + kSlopeStepKmh - std::max(0.0, target_kmh - kSlopeStepKmh);
    slope_deg_per_kmh_ = std::max((up - down) / span, kMinSlopeDegPerKmh);
    inverse_target_ = target_kmh;
  }
  const double error = target_kmh - speed_kmh;
  const double i_max = params_.fallback_max_integral_kmh;
  if (just_closed) {
    // Bumpless: the integral that makes the fallback send what was sent last.
    integral_kmh_ = (last_command_deg - c_star_deg_) / slope_deg_per_kmh_ - params_.fallback_kp * error;
  } else {
    integral_kmh_ += params_.fallback_ki_per_s * error * dt_s;
  }
  integral_kmh_ = std::clamp(integral_kmh_, -i_max, i_max);
  const double v_ref_offset = params_.fallback_kp * error + integral_kmh_;
  return std::clamp(c_star_deg_ + slope_deg_per_kmh_ * v_ref_offset, u_min_deg_, u_max_deg_);
}

TrustDecision TrustGate::step(const ddcnet::Ensemble& model, double speed_kmh, double target_kmh,
                              double dt_s, double ddc_command_deg,
                              std::span<const double> spread_kmh,
                              std::span<const double> predicted_in_loss_kmh,
                              double last_command_deg) {
  TrustDecision d;
  // ρ: the k-step residual against what the loss believed k ticks ago.
  const int k = params_.residual_lag_ticks;
  const auto slot = static_cast<std::size_t>(recorded_ % k);
  if (recorded_ >= k) {
    const double r = std::abs(speed_kmh - ring_[slot]);
    residual_kmh_ += dt_s / (params_.residual_time_constant_s + dt_s) * (r - residual_kmh_);
  }
  if (std::ssize(predicted_in_loss_kmh) >= k) {
    ring_[slot] = predicted_in_loss_kmh[static_cast<std::size_t>(k - 1)];
    ++recorded_;
  }
  double sum_sq = 0;
  for (double s : spread_kmh) sum_sq += s * s;
  d.spread_kmh = spread_kmh.empty() ? 0.0 : std::sqrt(sum_sq / static_cast<double>(spread_kmh.size()));
  d.residual_kmh = residual_kmh_;
  d.uncertainty_kmh = params_.spread_weight * d.spread_kmh + params_.residual_weight * d.residual_kmh;

  const bool was_active = weight_ > 0;
  if (!closed_ && d.uncertainty_kmh > params_.close_above_kmh) closed_ = true;
  if (closed_ && d.uncertainty_kmh < params_.open_below_kmh) closed_ = false;
  const double rate = dt_s / params_.blend_time_s;
  weight_ = std::clamp(weight_ + (closed_ ? rate : -rate), 0.0, 1.0);
  d.closed = closed_;
  d.fallback_weight = weight_;
  d.command_deg = ddc_command_deg;
  if (weight_ > 0) {
    d.fallback_command_deg =
        fallback(model, speed_kmh, target_kmh, dt_s, !was_active, last_command_deg);
    d.command_deg = (1.0 - weight_) * ddc_command_deg + weight_ * d.fallback_command_deg;
  }
  return d;
}

}  // namespace ddc::controller
