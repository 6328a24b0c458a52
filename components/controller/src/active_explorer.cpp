#include "ddc/controller/active_explorer.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <utility>

#include "ddc/controller/trust_gate.hpp"

namespace ddc::controller {
namespace {

std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

/// [0, 1) from 53 bits of the generator (the same mapping as the Random rule's).
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// The active part's Random rule: the same increments and limits, its own generator (seed + 1),
/// so its draws do not repeat the first part's.
control::RandomExplorerParams active_part_rule(control::RandomExplorerParams random) {
  ++random.seed;
  return random;
}

const ActiveAcquisitionParams& validated(const ActiveAcquisitionParams& active) {
  active.validate();
  return active;
}

}  // namespace

void ActiveAcquisitionParams::validate(const std::string& prefix) const {
  const auto fail = [&](const std::string& name, const std::string& value, const char* rule) {
    throw control::ControlError(prefix + "." + name + " = " + value + ": must be " + rule);
  };
  if (!(fraction > 0 && fraction < 1)) fail("fraction", number(fraction), "in (0, 1)");
  if (targets_kmh.empty()) fail("targets_kmh", "[]", "a non-empty list");
  for (double t : targets_kmh) {
    if (!(std::isfinite(t) && t > 0)) fail("targets_kmh", number(t), "> 0 km/h");
  }
  if (levels_per_target < 1) fail("levels_per_target", std::to_string(levels_per_target), ">= 1");
  if (!(neighborhood >= 0 && neighborhood < 1)) fail("neighborhood", number(neighborhood), "in [0, 1)");
  if (!(std::isfinite(dwell_s) && dwell_s > 0)) fail("dwell_s", number(dwell_s), "> 0 s");
  if (probes < 1) fail("probes", std::to_string(probes), ">= 1");
}

double ActiveExplorer::level_spread(const ddcnet::Ensemble& model, double level_kmh, double command_deg,
                                    const control::RandomExplorerParams& random, int probes,
                                    std::uint64_t seed) {
  const ddcnet::NetworkShape& shape = model.shape();
  const int horizon = shape.horizon;
  Eigen::MatrixXd inputs =
      steady_state_inputs(shape, level_kmh, Eigen::VectorXd::Constant(probes, command_deg));
  // The Random rule's increments, with a random sign each tick (the rule's sign follows the
  // speed, which the probe does not know): the command variety a dwell at the level produces.
  const double step = 0.5 * (std::abs(random.step_min_deg) + std::abs(random.step_max_deg));
  std::mt19937_64 rng(seed);
  const Eigen::Index first = shape.input_size() - horizon;
  for (int p = 0; p < probes; ++p) {
    double c = command_deg;
    for (int k = 0; k < horizon; ++k) {
      c += (unit(rng) < 0.5 ? -1.0 : 1.0) * step * unit(rng);
      c = std::clamp(c, random.u_min_deg, random.u_max_deg);
      inputs(first + k, p) = c;
    }
  }
  const Eigen::MatrixXd sigma = model.spread(inputs);  // horizon × probes
  double sum = 0;
  for (Eigen::Index p = 0; p < sigma.cols(); ++p) sum += std::sqrt(sigma.col(p).squaredNorm() / static_cast<double>(sigma.rows()));
  return sum / static_cast<double>(sigma.cols());
}

ActiveExplorer::ActiveExplorer(control::ScheduledExplorerParams scheduled, const ActiveAcquisitionParams& active,
                               double budget_s, ActiveFit fit)
    : active_(validated(active)),
      scheduled_params_([&] {
        scheduled.schedule.budget_s = budget_s * (1.0 - active.fraction);
        return scheduled;
      }()),
      switch_s_(budget_s * (1.0 - active.fraction)),
      fit_(std::move(fit)),
      scheduled_(scheduled_params_),
      random_(active_part_rule(scheduled_params_.random)) {
  if (!(std::isfinite(budget_s) && budget_s > 0)) {
    throw control::ControlError("exploration budget = " + number(budget_s) + " s: must be > 0");
  }
  if (!fit_) throw control::ControlError("active exploration: no fit function");
}

ActiveExplorer::ActiveExplorer(control::ScheduledExplorerParams scheduled, const ActiveAcquisitionParams& active,
                               double budget_s, const ddcnet::Ensemble& model, bool skip_first_part)
    : active_(validated(active)),
      scheduled_params_([&] {
        scheduled.schedule.budget_s = skip_first_part ? budget_s : budget_s * (1.0 - active.fraction);
        return scheduled;
      }()),
      switch_s_(skip_first_part ? 0.0 : budget_s * (1.0 - active.fraction)),
      given_(model),
      scheduled_(scheduled_params_),
      random_(active_part_rule(scheduled_params_.random)) {
  if (!(std::isfinite(budget_s) && budget_s > 0)) {
    throw control::ControlError("exploration budget = " + number(budget_s) + " s: must be > 0");
  }
  if (model.size() < 2) {
    throw control::ControlError("active exploration: the model has " + std::to_string(model.size()) +
                                " member(s); its spread needs an ensemble of at least 2");
  }
}

void ActiveExplorer::reset() {
  scheduled_.reset();
  random_.reset();
  model_.reset();
  rows_.clear();
  candidates_.clear();
  commands_.clear();
  visits_.clear();
  dwells_.clear();
  started_ = false;
  start_time_s_ = 0;
  dwell_end_s_ = 0;
  current_target_kmh_ = 0;
}

void ActiveExplorer::start_active() {
  model_ = given_ ? *given_ : fit_(rows_);
  rows_ = {};  // only the fit needed them
  if (model_->size() < 2) {
    throw control::ControlError("active exploration: the fitted model has " + std::to_string(model_->size()) +
                                " member(s); its spread needs an ensemble of at least 2");
  }
  const control::RandomExplorerParams& random = scheduled_params_.random;
  const SteadyStateInverse inverse(random.u_min_deg, random.u_max_deg);
  std::uint64_t probe_seed = active_.seed;
  for (double target : active_.targets_kmh) {
    for (int i = 0; i < active_.levels_per_target; ++i) {
      const double f = active_.levels_per_target == 1
                           ? 0.0
                           : -active_.neighborhood + 2.0 * active_.neighborhood * i / (active_.levels_per_target - 1);
      const double level = std::max(0.0, target * (1.0 + f));
      const double command = inverse.command_for(*model_, level);
      candidates_.emplace_back(level, level_spread(*model_, level, command, random, active_.probes, probe_seed++));
      commands_.push_back(command);
      visits_.push_back(0);
    }
  }
}

void ActiveExplorer::next_dwell(double elapsed_s) {
  std::size_t best = 0;
  double best_score = -1;
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    const double score = candidates_[i].second / (1.0 + visits_[i]);
    if (score > best_score) {
      best_score = score;
      best = i;
    }
  }
  ++visits_[best];
  dwells_.push_back({elapsed_s, candidates_[best].first, commands_[best], best_score, candidates_[best].second});
  random_.restart_command(commands_[best]);
  current_target_kmh_ = candidates_[best].first;
  dwell_end_s_ = elapsed_s + active_.dwell_s;
}

double ActiveExplorer::step(const control::ControlContext& ctx) {
  if (!started_) {
    started_ = true;
    start_time_s_ = ctx.time_s;
  }
  const double elapsed = ctx.time_s - start_time_s_;
  double command = 0;
  // Half a tick of tolerance: tick times are k · period in floating point.
  if (elapsed < switch_s_ - 1e-6) {
    command = scheduled_.step(ctx);
    current_target_kmh_ = scheduled_.current_target_kmh();
  } else {
    if (!model_) {
      start_active();
      // The Random rule carries on from where the first part left the command.
      random_.restart_command(ctx.last_command_deg);
    }
    if (dwells_.empty() || elapsed >= dwell_end_s_ - 1e-6) next_dwell(elapsed);
    const double target = current_target_kmh_;
    control::ControlContext active = ctx;
    active.target_kmh = std::span<const double>(&target, 1);
    command = random_.step(active);
  }
  if (!model_ && !given_) {
    rows_.push_back(ddcnet::StreamRow{ctx.time_s, ctx.state.speed_kmh, ctx.state.accel_mps2, ctx.state.ankle_deg,
                                      ctx.state.ankle_vel_dps, command, current_target_kmh_});
  }
  return command;
}

}  // namespace ddc::controller
