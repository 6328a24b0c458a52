#include "ddc/control/pid1.hpp"

#include <algorithm>

#include "checks.hpp"

namespace ddc::control {

void Pid1Params::validate() const {
  detail::require_non_negative("pid1.kp", kp);
  detail::require_non_negative("pid1.ki", ki);
  detail::require_non_negative("pid1.kd", kd);
  detail::require_finite("pid1.offset_deg", offset_deg);
  detail::require_non_negative("pid1.derivative_tau_s", derivative_tau_s);
  detail::require_ordered("pid1.u_min_deg", u_min_deg, "pid1.u_max_deg", u_max_deg, false);
  detail::require_non_negative("pid1.slew_rate_dps", slew_rate_dps);
  detail::require_positive("pid1.nominal_period_s", nominal_period_s);
}

Pid1::Pid1(const Pid1Params& params) : ticks_("pid1") { set_params(params); }

void Pid1::set_params(const Pid1Params& params) {
  params.validate();
  params_ = params;
}

void Pid1::reset() {
  ticks_.reset();
  integral_deg_ = 0;
  previous_speed_kmh_ = 0;
  speed_rate_kmhps_ = 0;
}

double Pid1::limit(double u_deg, double last_command_deg, double dt_s) const {
  if (params_.slew_rate_dps > 0) {
    const double max_step_deg = params_.slew_rate_dps * dt_s;
    u_deg = std::clamp(u_deg, last_command_deg - max_step_deg, last_command_deg + max_step_deg);
  }
  // Range last, so the output is inside [u_min, u_max] even if the last command was not.
  return std::clamp(u_deg, params_.u_min_deg, params_.u_max_deg);
}

double Pid1::step(const ControlContext& ctx) {
  detail::check_context("pid1", ctx);
  const bool first_tick = ticks_.first_tick();
  const double dt_s = ticks_.advance(ctx.time_s, params_.nominal_period_s);

  const double speed_kmh = ctx.state.speed_kmh;
  const double error_kmh = ctx.target_kmh[0] - speed_kmh;

  // Differentiate the measurement, not the error: a target step then moves only P and I.
  const double raw_rate_kmhps = first_tick ? 0.0 : (speed_kmh - previous_speed_kmh_) / dt_s;
  const double blend = dt_s / (params_.derivative_tau_s + dt_s);  // backward-Euler low-pass
  speed_rate_kmhps_ += blend * (raw_rate_kmhps - speed_rate_kmhps_);
  previous_speed_kmh_ = speed_kmh;

  const double without_integral_deg =
      params_.offset_deg + params_.kp * error_kmh - params_.kd * speed_rate_kmhps_;
  const double increment_deg = params_.ki * error_kmh * dt_s;
  const double unlimited_deg = without_integral_deg + integral_deg_ + increment_deg;
  const double limited_deg = limit(unlimited_deg, ctx.last_command_deg, dt_s);

  const bool pushes_into_limit = limited_deg != unlimited_deg && increment_deg != 0 &&
                                 (unlimited_deg > limited_deg) == (increment_deg > 0);
  if (pushes_into_limit) {
    // Integrate only as far as puts the output on the active limit; never past it, and never
    // against the increment (the P or D term alone may already be beyond the limit).
    const double on_limit_deg = limited_deg - without_integral_deg;
    integral_deg_ = increment_deg > 0 ? std::max(integral_deg_, on_limit_deg)
                                      : std::min(integral_deg_, on_limit_deg);
  } else {
    integral_deg_ += increment_deg;
  }
  return limited_deg;
}

}  // namespace ddc::control
