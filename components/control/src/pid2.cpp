#include "ddc/control/pid2.hpp"

#include <algorithm>

#include "checks.hpp"

namespace ddc::control {

namespace {
constexpr double kKmhPerMps = 3.6;  // 1 m/s² = 3.6 km/h/s
}

void Pid2Params::validate() const {
  detail::require_non_negative("pid2.kp", kp);
  detail::require_non_negative("pid2.kd", kd);
  detail::require_positive("pid2.t_delay_s", t_delay_s);
  detail::require_ordered("pid2.u_min_deg", u_min_deg, "pid2.u_max_deg", u_max_deg, false);
  detail::require_within("pid2.initial_deg", initial_deg, u_min_deg, u_max_deg);
  detail::require_positive("pid2.nominal_period_s", nominal_period_s);
}

Pid2::Pid2(const Pid2Params& params) : ticks_("pid2") {
  set_params(params);
  reset();
}

void Pid2::set_params(const Pid2Params& params) {
  params.validate();
  params_ = params;
  command_deg_ = std::clamp(command_deg_, params_.u_min_deg, params_.u_max_deg);
}

void Pid2::reset() {
  ticks_.reset();
  command_deg_ = params_.initial_deg;
  previous_accel_error_kmhps_ = 0;
}

double Pid2::step(const ControlContext& ctx) {
  detail::check_context("pid2", ctx);
  const bool first_tick = ticks_.first_tick();
  const double dt_s = ticks_.advance(ctx.time_s, params_.nominal_period_s);

  const double target_accel_kmhps = (ctx.target_kmh[0] - ctx.state.speed_kmh) / params_.t_delay_s;
  const double accel_kmhps = ctx.state.accel_mps2 * kKmhPerMps;
  const double accel_error_kmhps = target_accel_kmhps - accel_kmhps;
  const double error_change_kmhps =
      first_tick ? 0.0 : accel_error_kmhps - previous_accel_error_kmhps_;
  previous_accel_error_kmhps_ = accel_error_kmhps;

  // ∫(kp·e_a + kd·ė_a) dt over one tick: kp·e_a·dt + kd·Δe_a.
  command_deg_ += params_.kp * accel_error_kmhps * dt_s + params_.kd * error_change_kmhps;
  command_deg_ = std::clamp(command_deg_, params_.u_min_deg, params_.u_max_deg);
  return command_deg_;
}

}  // namespace ddc::control
