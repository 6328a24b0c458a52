#include "ddc/controller/control_loop.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <utility>

namespace ddc::controller {
namespace {

SafetyParams with_limits(SafetyParams safety, const ControllerParams& params) {
  safety.u_min_deg = params.u_min_deg;
  return safety;
}

std::string fault_names(Faults faults) {
  std::string text;
  for (std::uint32_t bit = 1; bit != 0 && bit <= faults.bits; bit <<= 1) {
    if ((faults.bits & bit) == 0) continue;
    if (!text.empty()) text += ", ";
    text += fault_name(static_cast<Fault>(bit));
  }
  return text;
}

/// The schedule's budget counts as over this close below it [s], so float noise in node
/// times (ns → s) cannot add a step: budget_s at 5 Hz is exactly budget_s · 5 steps.
constexpr double kBudgetTolerance_s = 1e-6;

double rms(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

std::string seconds_text(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", s);
  return buffer;
}

}  // namespace

ControlLoop::ControlLoop(const ControllerParams& params, SafetyParams safety,
                         const std::optional<ddcnet::Ensemble>& model, Stopwatch stopwatch,
                         const ScheduledModeParams& scheduled)
    : params_(params),
      pid1_(params.pid1),
      pid2_(params.pid2),
      random_(params.random),
      scheduled_(scheduled_explorer_params(params.random, scheduled)),
      scheduled_params_(scheduled),
      ddc_(model ? std::make_unique<DdcController>(*model, params.ddc) : nullptr),
      safety_(with_limits(safety, params)),
      ramp_(params.u_min_deg, safety.release_rate_dps),
      stopwatch_(std::move(stopwatch)),
      target_(TargetProfile::constant(0.0, 0.0)),
      last_command_deg_(params.u_min_deg) {}

ControlLoop::ControlLoop(const ControllerParams& params, SafetyParams safety, const ddcnet::Model& model,
                         Stopwatch stopwatch, const ScheduledModeParams& scheduled)
    : ControlLoop(params, safety, std::optional<ddcnet::Ensemble>(std::in_place, model), std::move(stopwatch),
                  scheduled) {}

control::Controller& ControlLoop::controller(Mode mode) {
  switch (mode) {
    case Mode::kRandom:
      return random_;
    case Mode::kScheduled:
      return scheduled_;
    case Mode::kPid1:
      return pid1_;
    case Mode::kPid2:
      return pid2_;
    case Mode::kDdc:
      if (ddc_) return *ddc_;
      break;
    case Mode::kSpc:
      if (spc_) return *spc_;
      break;
    case Mode::kDeepc:
      if (deepc_) return *deepc_;
      break;
    case Mode::kActive:
      if (active_) return *active_;
      break;
    case Mode::kIdle:
      break;
  }
  throw control::ControlError("mode " + std::string(mode_name(mode)) + " has no controller");
}

void ControlLoop::start(double now_s) {
  safety_.start();
  trust_ticks_ = 0;
  trust_closed_ticks_ = 0;
  ramp_.clear();
  ramp_pending_ = false;
  driving_ = false;
  last_command_deg_ = params_.u_min_deg;
  speed_kmh_.reset();
  ankle_deg_.reset();
  pid1_.reset();
  pid2_.reset();
  random_.reset();
  scheduled_.reset();
  if (active_) active_->reset();
  if (ddc_) ddc_->reset();
  if (spc_) spc_->reset();
  if (deepc_) deepc_->reset();
  reset_control();
  refresh(now_s);
}

void ControlLoop::on_vehicle_state(double now_s, double stamp_s, double speed_kmh, bool valid) {
  const bool usable = valid && std::isfinite(speed_kmh);
  if (usable) speed_kmh_ = speed_kmh;
  safety_.on_vehicle_state(now_s, std::isfinite(stamp_s) ? stamp_s : now_s, usable);
  if (!usable) refresh(now_s);  // release now, not at the next safety tick
}

bool ControlLoop::on_joint_state(double now_s, double stamp_s, double ankle_deg) {
  if (!std::isfinite(ankle_deg)) return false;
  ankle_deg_ = ankle_deg;
  safety_.on_joint_state(now_s, std::isfinite(stamp_s) ? stamp_s : now_s);
  return true;
}

std::optional<std::string> ControlLoop::switch_refusal(Mode mode) const {
  if (mode == Mode::kDdc && !ddc_) {
    return "mode ddc: no model loaded (set model_file or publish trainer/model)";
  }
  if ((mode == Mode::kSpc || mode == Mode::kDeepc) && !spc_) {
    return "mode " + std::string(mode_name(mode)) + ": no data loaded (set predictive.data_file to a stream CSV)";
  }
  if (mode == Mode::kActive && (!ddc_ || ddc_->ensemble_size() < 2)) {
    return std::string("mode active: ") +
           (ddc_ ? "the model is a single network; its spread needs an ensemble of at least 2 members"
                 : "no model loaded (set model_file or publish trainer/model; an ensemble of at least 2 members)");
  }
  return std::nullopt;
}

std::unique_ptr<ActiveExplorer> ControlLoop::make_active() const {
  return std::make_unique<ActiveExplorer>(scheduled_explorer_params(params_.random, scheduled_params_),
                                          scheduled_params_.active, scheduled_params_.active_budget_s,
                                          ddc_->model(), /*skip_first_part=*/true);
}

void ControlLoop::set_mode(Mode mode, double now_s) {
  if (mode == mode_) return;
  if (const auto refusal = switch_refusal(mode)) throw control::ControlError(*refusal);
  if (mode == Mode::kActive) active_ = make_active();
  const Mode old = mode_;
  mode_ = mode;
  reset_control();
  push(LoopEvent::Kind::kModeSwitched,
       "mode " + std::string(mode_name(old)) + " -> " + std::string(mode_name(mode)));
  refresh(now_s);
}

void ControlLoop::set_model(const ddcnet::Ensemble& model) {
  if (ddc_) {
    ddc_->set_model(model);
  } else {
    ddc_ = std::make_unique<DdcController>(model, params_.ddc);
  }
  // Mode active explores where the model in use is unsure: a new model, a new explorer.
  if (active_ || mode_ == Mode::kActive) {
    if (ddc_->ensemble_size() >= 2) {
      active_ = make_active();
    } else {
      active_.reset();  // in mode active: the missing-model fault releases the pedal
    }
  }
  push(LoopEvent::Kind::kModel,
       "model: horizon " + std::to_string(ddc_->horizon()) + ", dataset '" +
           model.members().front().metadata().dataset_id + "'" +
           (model.size() > 1 ? ", ensemble of " + std::to_string(model.size()) + " members" : std::string()));
}

void ControlLoop::set_model(const ddcnet::Model& model) { set_model(ddcnet::Ensemble(model)); }

void ControlLoop::set_clock_stalled(bool stalled, double now_s) {
  safety_.set_clock_stalled(stalled);
  refresh(now_s);
}

void ControlLoop::set_predictive_data(const std::vector<control::IoSeries>& data, const std::string& source) {
  const control::PredictiveModel spc = control::fit_spc(data, params_.predictive.spc);
  const control::PredictiveModel deepc = control::fit_deepc(data, params_.predictive.deepc);
  auto spc_controller = std::make_unique<control::PredictiveController>("spc", spc.problem, params_.predictive.spc.mpc);
  auto deepc_controller =
      std::make_unique<control::PredictiveController>("deepc", deepc.problem, params_.predictive.deepc.mpc);
  spc_ = std::move(spc_controller);
  deepc_ = std::move(deepc_controller);
  const control::DataDiagnostics& d = deepc.diagnostics;
  push(LoopEvent::Kind::kModel,
       "predictive data: '" + source + "', " + std::to_string(d.windows) + " windows, input Hankel rank " +
           std::to_string(d.input_hankel_rank) + " of " + std::to_string(d.input_hankel_depth) +
           (d.persistently_exciting ? " (persistently exciting)" : " (NOT persistently exciting)") +
           ", SPC fit rms " + std::to_string(spc.diagnostics.fit_rms_kmh) + " km/h");
}

const control::PredictiveController* ControlLoop::predictive(Mode mode) const {
  if (mode == Mode::kSpc) return spc_.get();
  if (mode == Mode::kDeepc) return deepc_.get();
  return nullptr;
}

bool ControlLoop::controller_missing() const {
  return (mode_ == Mode::kDdc && !ddc_) || ((mode_ == Mode::kSpc || mode_ == Mode::kDeepc) && !spc_) ||
         (mode_ == Mode::kActive && !active_);
}

void ControlLoop::e_stop(double now_s) {
  safety_.e_stop();
  refresh(now_s);
}

std::optional<std::string> ControlLoop::rearm(double now_s) {
  safety_.set_model_missing(controller_missing());
  std::optional<std::string> refusal = safety_.rearm(now_s);
  if (refusal) return refusal;
  push(LoopEvent::Kind::kArmed, "re-armed in mode " + std::string(mode_name(mode_)));
  // Always a fresh start: no integral, filter or warm start carried over from before the fault.
  reset_control();
  refresh(now_s);
  return std::nullopt;
}

void ControlLoop::on_trust(const TrustDecision& d) {
  ++trust_ticks_;
  if (d.closed) ++trust_closed_ticks_;
  if (d.closed == trust_closed_) return;
  trust_closed_ = d.closed;
  const TrustParams& p = ddc_->params().trust;
  char text[256];
  if (d.closed) {
    std::snprintf(text, sizeof text,
                  "ddc trust gate closed: uncertainty %.3f km/h > %.3f (spread %.3f, residual %.3f); "
                  "blending towards the fallback PI over %.2f s",
                  d.uncertainty_kmh, p.close_above_kmh, d.spread_kmh, d.residual_kmh, p.blend_time_s);
    push(LoopEvent::Kind::kTrustClosed, text);
  } else {
    std::snprintf(text, sizeof text,
                  "ddc trust gate opened: uncertainty %.3f km/h < %.3f (spread %.3f, residual %.3f); "
                  "back to full DDC over %.2f s",
                  d.uncertainty_kmh, p.open_below_kmh, d.spread_kmh, d.residual_kmh, p.blend_time_s);
    push(LoopEvent::Kind::kTrustOpened, text);
  }
}

void ControlLoop::reset_control() {
  // A reset opens the gate (TrustGate::reset); the next closing is reported again.
  trust_closed_ = false;
  if (mode_ != Mode::kIdle && !controller_missing()) controller(mode_).reset();
  estimator_.reset();
  last_step_s_.reset();
  schedule_start_s_.reset();
}

std::optional<double> ControlLoop::schedule_elapsed_s(double now_s) const {
  if ((mode_ != Mode::kScheduled && mode_ != Mode::kActive) || !schedule_start_s_) return std::nullopt;
  return now_s - *schedule_start_s_;
}

bool ControlLoop::schedule_done(double now_s) {
  const std::optional<double> elapsed_s = schedule_elapsed_s(now_s);
  const bool active = mode_ == Mode::kActive;
  const double budget_s = active ? scheduled_params_.active_budget_s : scheduled_.params().schedule.budget_s;
  if (!driving_ || !elapsed_s || *elapsed_s < budget_s - kBudgetTolerance_s) return false;
  mode_ = Mode::kIdle;
  reset_control();
  push(LoopEvent::Kind::kScheduleDone, std::string(active ? "active" : "scheduled") + " exploration: budget of " +
                                           seconds_text(budget_s) + " s done; mode " + (active ? "active" : "scheduled") +
                                           " -> idle (pedal released)");
  refresh(now_s);  // driving stops: the release ramp starts from the last command
  return true;
}

void ControlLoop::refresh(double now_s) {
  safety_.set_model_missing(controller_missing());
  const SafetyEvents events = safety_.evaluate(now_s);
  if (events.raised.any()) push(LoopEvent::Kind::kFault, "fault: " + safety_.describe(events.raised));
  if (events.cleared.any()) push(LoopEvent::Kind::kFaultCleared, "fault cleared: " + fault_names(events.cleared));
  if (events.released) {
    push(LoopEvent::Kind::kReleased, "released: " + safety_.describe(safety_.faults()) +
                                         " (re-arm needed once it clears)");
  }
  if (events.armed) push(LoopEvent::Kind::kArmed, "armed automatically (arm_on_activate)");
  const bool drive = safety_.armed() && mode_ != Mode::kIdle;
  if (driving_ && !drive) {
    ramp_.start(last_command_deg_, now_s);
    ramp_pending_ = true;
  } else if (!driving_ && drive) {
    reset_control();
    ramp_.clear();
    ramp_pending_ = false;
  }
  driving_ = drive;
}

TickResult ControlLoop::tick(double now_s) {
  refresh(now_s);
  schedule_done(now_s);
  TickResult r;
  r.time_s = now_s;
  r.mode = mode_;
  r.speed_kmh = speed_kmh_.value_or(0.0);
  const double period_s = params_.control_period_s();
  const control::PredictiveController* mpc = predictive(mode_);
  const std::size_t n = mode_ == Mode::kDdc && ddc_ ? static_cast<std::size_t>(ddc_->horizon())
                        : mpc                        ? static_cast<std::size_t>(mpc->horizon())
                                                     : 1;
  targets_.resize(n);
  target_.sample(now_s + period_s, period_s, targets_);
  r.target_kmh = targets_.front();

  if (driving_ && speed_kmh_ && ankle_deg_) {
    try {
      const double dt_s = last_step_s_ ? now_s - *last_step_s_ : period_s;
      control::ControlContext ctx;
      ctx.time_s = now_s;
      ctx.state = estimator_.update(*speed_kmh_, *ankle_deg_, dt_s);
      ctx.target_kmh = targets_;
      ctx.last_command_deg = last_command_deg_;
      control::Controller& c = controller(mode_);
      const long accepted_before = mode_ == Mode::kDdc ? ddc_->adaptation().accepted : 0;
      const std::int64_t t0_ns = stopwatch_ ? stopwatch_() : 0;
      r.command_deg = c.step(ctx);
      const std::int64_t t1_ns = stopwatch_ ? stopwatch_() : 0;
      r.solve_time_us = static_cast<double>(t1_ns - t0_ns) / 1e3;
      r.stepped = true;
      last_step_s_ = now_s;
      if ((mode_ == Mode::kScheduled || mode_ == Mode::kActive) && !schedule_start_s_) schedule_start_s_ = now_s;
      if (mode_ == Mode::kDdc) {
        const DdcController::Solution& s = ddc_->last_solution();
        r.predicted_kmh = s.predicted_kmh;
        r.loss = s.loss;
        r.spread_kmh = rms(s.spread_kmh);
        r.trust_enabled = ddc_->trust_enabled();
        if (r.trust_enabled) on_trust(s.trust);
        r.trust = s.trust;
        if (ddc_->adaptation().accepted != accepted_before) {
          push(LoopEvent::Kind::kAdaptation, "ddc online adaptation " + ddc_->adaptation().last);
        }
      }
      if (mpc) {
        const control::PredictiveController::Solution& s = mpc->last_solution();
        r.predicted_kmh = s.predicted_kmh;
        r.loss = s.tracking_cost;
        if (s.kept_previous) push(LoopEvent::Kind::kSolver, std::string(mode_name(mode_)) + ": " + s.status);
      }
    } catch (const std::exception& e) {
      safety_.step_failed(std::string(mode_name(mode_)) + ": " + e.what());
      refresh(now_s);
      r = TickResult{};
      r.time_s = now_s;
      r.mode = mode_;
      r.target_kmh = targets_.front();
      r.speed_kmh = speed_kmh_.value_or(0.0);
    }
  }
  // The schedule's target of this tick (before its first step: the first segment's).
  if (mode_ == Mode::kScheduled) r.target_kmh = scheduled_.current_target_kmh();
  if (mode_ == Mode::kActive && active_) r.target_kmh = active_->current_target_kmh();
  if (!r.stepped) {
    r.command_deg = ramp_.value(now_s);
    if (ramp_.done(now_s)) ramp_pending_ = false;
  }
  last_command_deg_ = r.command_deg;
  return r;
}

std::optional<double> ControlLoop::safety_tick(double now_s) {
  refresh(now_s);
  if (driving_ || !ramp_pending_) return std::nullopt;
  const double command_deg = ramp_.value(now_s);
  if (ramp_.done(now_s)) ramp_pending_ = false;
  last_command_deg_ = command_deg;
  return command_deg;
}

std::string ControlLoop::adaptation_text() const {
  if (!ddc_ || !ddc_->params().adapt.enabled) return "off";
  const AdaptationStats& a = ddc_->adaptation();
  std::string text = std::to_string(a.accepted) + " of " + std::to_string(a.attempts) + " updates accepted, " +
                     std::to_string(a.skipped) + " skipped (too few rows)";
  if (!a.last.empty()) text += "; last " + a.last;
  return text;
}

std::vector<LoopEvent> ControlLoop::take_events() { return std::exchange(events_, {}); }

}  // namespace ddc::controller
