#include "ddc/control/random_explorer.hpp"

#include <algorithm>

#include "checks.hpp"

namespace ddc::control {

namespace {

/// The top 53 bits of one draw scaled to [0, 1): exact in a double and the same on every
/// platform, unlike std::uniform_real_distribution, whose algorithm is unspecified.
double uniform01(std::mt19937_64& rng) {
  constexpr double kTwoToMinus53 = 1.0 / 9007199254740992.0;
  return static_cast<double>(rng() >> 11) * kTwoToMinus53;
}

}  // namespace

void RandomExplorerParams::validate() const {
  detail::require_ordered("random.step_min_deg", step_min_deg, "random.step_max_deg", step_max_deg,
                          true);
  detail::require_ordered("random.u_min_deg", u_min_deg, "random.u_max_deg", u_max_deg, false);
  detail::require_within("random.initial_deg", initial_deg, u_min_deg, u_max_deg);
}

RandomExplorer::RandomExplorer(const RandomExplorerParams& params) : params_(params) {
  params_.validate();
  reset();
}

void RandomExplorer::reset() {
  rng_.seed(params_.seed);
  command_deg_ = params_.initial_deg;
}

void RandomExplorer::restart_command(double command_deg) {
  detail::require_finite("random: restart command_deg", command_deg);
  command_deg_ = std::clamp(command_deg, params_.u_min_deg, params_.u_max_deg);
}

double RandomExplorer::step(const ControlContext& ctx) {
  detail::check_context("random", ctx);
  const double step_deg =
      params_.step_min_deg + (params_.step_max_deg - params_.step_min_deg) * uniform01(rng_);
  command_deg_ += ctx.state.speed_kmh <= ctx.target_kmh[0] ? step_deg : -step_deg;
  command_deg_ = std::clamp(command_deg_, params_.u_min_deg, params_.u_max_deg);
  return command_deg_;
}

}  // namespace ddc::control
