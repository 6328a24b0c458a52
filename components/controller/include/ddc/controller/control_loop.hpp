#pragma once
/// @file
/// Everything the controller node does per tick, without DDS: the measured inputs, the mode
/// (idle | random | pid1 | pid2 | ddc | scheduled) and its switching rules, the target profile, the model
/// hot swap, the safety supervisor and the release ramp. The node only turns messages into
/// calls and results into messages.
///
/// The control path is tools/ddc_experiment's run_episode: per tick a control::StateEstimator
/// fed with the newest speed and ankle angle, then control::Controller::step(ControlContext)
/// of the selected mode, with ctx.last_command_deg the command sent at the previous tick.
///
/// Mode scheduled (beyond the paper) steps a control::ScheduledExplorer: the schedule clock
/// starts at its first step after every reset (entering the mode, activation, arming, a
/// re-arm), the target it reports is the schedule's, not the profile's, and at the first tick
/// schedule.budget_s or more after that first step the loop switches itself to idle (a
/// kScheduleDone event; the pedal is released through the release ramp).
///
/// Mode active (issue 12 item 3) does the same with a controller::ActiveExplorer built, at the
/// switch, from the loaded model (an ensemble of at least 2 members): its dwells go to the levels
/// near active.targets_kmh where the model disagrees most, for active.budget_s. A new model
/// while in mode active rebuilds the explorer (its dwells start again).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/control/data_driven_predictive.hpp"
#include "ddc/control/pid1.hpp"
#include "ddc/control/predictive_controller.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/control/random_explorer.hpp"
#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/control/state_estimator.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/controller/controller_params.hpp"
#include "ddc/controller/ddc_controller.hpp"
#include "ddc/controller/mode.hpp"
#include "ddc/controller/safety.hpp"
#include "ddc/controller/target_profile.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"

namespace ddc::controller {

/// The result of one control tick.
struct TickResult {
  double time_s = 0;                  ///< node time of the tick [s]
  Mode mode = Mode::kIdle;
  bool stepped = false;               ///< the mode's controller ran (armed, not idle, no fault)
  double command_deg = 0;             ///< the command to send [deg]
  /// Target for the tick the command takes effect (t+1) [km/h]; in mode scheduled the
  /// schedule's target the command was computed for (ScheduledExplorer::current_target_kmh).
  double target_kmh = 0;
  double speed_kmh = 0;               ///< newest measured speed [km/h]
  std::vector<double> predicted_kmh;  ///< ddc, spc, deepc: s_{t+1..t+N}; empty otherwise
  double loss = 0;                    ///< ddc: the optimized sequence's loss; spc/deepc: its tracking cost; 0 otherwise
  double solve_time_us = 0;           ///< wall time of Controller::step() [µs]; 0 if not stepped
  /// Issue 12 (ddc mode, stepped; 0 otherwise): rms over the horizon of the ensemble members'
  /// spread for the chosen plan [km/h] (0 for one network).
  double spread_kmh = 0;
  /// The trust gate's decision at this tick; trust_enabled false without a gate (or not ddc).
  bool trust_enabled = false;
  TrustDecision trust;
};

/// One thing that happened, for the node's log and diagnostics.
struct LoopEvent {
  /// kScheduleDone: mode scheduled's budget is over and the loop switched itself to idle.
  /// kSolver: spc/deepc's QP did not converge and the previous plan was kept (a warning).
  /// kTrustClosed / kTrustOpened: ddc's trust gate closed (the command blends towards the
  /// fallback) or opened again (back to full DDC); the text gives the uncertainty and bounds.
  /// kAdaptation: ddc's online adaptation accepted or rejected an update (ddc.adapt.*).
  enum class Kind : std::uint8_t {
    kFault, kFaultCleared, kReleased, kArmed, kModeSwitched, kModel, kScheduleDone, kSolver,
    kTrustClosed, kTrustOpened, kAdaptation
  };
  Kind kind;
  std::string text;
};

/// The per-tick logic of the controller node. Not thread-safe: call it from one thread.
class ControlLoop {
 public:
  /// A steady clock in ns for the solve time (the core reads no clock itself); may be empty
  /// (solve times are then 0).
  using Stopwatch = std::function<std::int64_t()>;

  /// @param params   every controller parameter (limits, period, gains)
  /// @param safety   the safety parameters (u_min_deg is taken from @p params)
  /// @param model    a model for ddc mode, if one is loaded: a ddcnet::Ensemble whose mean
  ///                  prediction the optimizer uses (one member = the paper's single model)
  /// @param scheduled mode scheduled's schedule (its Random rule is @p params .random)
  /// @throws control::ControlError for a model the DDC controller cannot drive or bad params
  ///         (a bad schedule: "schedule.<field> = value: reason").
  ControlLoop(const ControllerParams& params, SafetyParams safety,
              const std::optional<ddcnet::Ensemble>& model, Stopwatch stopwatch = {},
              const ScheduledModeParams& scheduled = {});
  /// As above with a single model (a one-member ensemble).
  ControlLoop(const ControllerParams& params, SafetyParams safety, const ddcnet::Model& model,
              Stopwatch stopwatch = {}, const ScheduledModeParams& scheduled = {});

  /// Activation at @p now_s: disarmed (SafetySupervisor::start), the command at u_min with no
  /// ramp, every controller and the estimator reset, no measurement yet.
  void start(double now_s);

  // --- inputs ------------------------------------------------------------------------------
  /// A vehicle/state: speed [km/h] and its valid flag; a non-finite speed counts as invalid.
  void on_vehicle_state(double now_s, double stamp_s, double speed_kmh, bool valid);
  /// A joint_state: the ankle angle [deg]; a non-finite angle is ignored (returns false).
  bool on_joint_state(double now_s, double stamp_s, double ankle_deg);

  // --- commands ----------------------------------------------------------------------------
  /// Why switching to @p mode is refused (ddc without a model), or std::nullopt.
  std::optional<std::string> switch_refusal(Mode mode) const;
  /// Switches to @p mode (no-op if it is the current one): the new controller and the
  /// estimator are reset. @throws control::ControlError with switch_refusal()'s reason.
  void set_mode(Mode mode, double now_s);
  /// The mode at construction, unchecked: ddc without a model is the kNoModel fault.
  void set_initial_mode(Mode mode) { mode_ = mode; }
  Mode mode() const { return mode_; }

  void set_target(TargetProfile profile) { target_ = std::move(profile); }
  const TargetProfile& target() const { return target_; }

  /// Hot swap (between ticks): the DDC controller takes @p model (keeping its warm start when
  /// the horizon is unchanged), or is created with it. @throws control::ControlError (and keeps
  /// the old model) if the model's shape does not fit. The kModel event's text names the
  /// horizon, member 0's dataset and, for more than one member, the member count.
  void set_model(const ddcnet::Ensemble& model);
  /// As set_model(Ensemble) with a single model (a one-member ensemble).
  void set_model(const ddcnet::Model& model);
  bool has_model() const { return ddc_ != nullptr; }

  /// Modes spc and deepc (issue 17): builds both from @p data (the exploration stream's
  /// series) with params().predictive; @p source names the data in the kModel event.
  /// @throws control::ControlError (and keeps the old ones) for data they cannot use.
  void set_predictive_data(const std::vector<control::IoSeries>& data, const std::string& source);
  bool has_predictive_data() const { return spc_ != nullptr; }
  /// The last spc / deepc plan (commands, predictions, QP status), or null without data.
  const control::PredictiveController* predictive(Mode mode) const;
  /// Members of the current model (1 = a single network), 0 without one.
  int model_members() const { return ddc_ ? ddc_->ensemble_size() : 0; }
  /// N of the current model, 0 without one.
  int horizon() const { return ddc_ ? ddc_->horizon() : 0; }

  /// Latches the e-stop fault: the command ramps to u_min.
  void e_stop(double now_s);
  /// The node's sim clock stalled (true) or advances again (false): a fault condition while true.
  void set_clock_stalled(bool stalled, double now_s);
  /// Re-arms if no fault condition is present: clears latched faults and resets the current
  /// controller and the estimator (no integral carried over). @return the refusal reason.
  std::optional<std::string> rearm(double now_s);

  // --- time --------------------------------------------------------------------------------
  /// One control tick at @p now_s (strictly after the previous one): evaluates the faults; if
  /// armed, not idle and fault-free, steps the mode's controller, else takes the ramp value.
  TickResult tick(double now_s);
  /// The fast safety check at @p now_s: evaluates the faults (so a stale stream is seen
  /// between control ticks) and, while the release ramp is still above u_min (or reaches it
  /// now), returns the ramp command to send at once.
  std::optional<double> safety_tick(double now_s);

  // --- state -------------------------------------------------------------------------------
  bool armed() const { return safety_.armed(); }
  Faults faults() const { return safety_.faults(); }
  std::string describe_faults() const { return safety_.describe(safety_.faults()); }
  /// The command sent last (tick or safety_tick) [deg].
  double last_command_deg() const { return last_command_deg_; }
  const ControllerParams& params() const { return params_; }
  /// Mode scheduled's explorer (its schedule() and current_target_kmh()).
  const control::ScheduledExplorer& scheduled_explorer() const { return scheduled_; }
  /// Mode active's explorer (its dwells and current_target_kmh()), or null before the first
  /// switch to mode active.
  const ActiveExplorer* active_explorer() const { return active_.get(); }
  /// Mode active's length (active.budget_s) [s].
  double params_active_budget_s() const { return scheduled_params_.active_budget_s; }
  /// Seconds since the schedule's first step [s], or std::nullopt before it (or not in mode
  /// scheduled or active).
  std::optional<double> schedule_elapsed_s(double now_s) const;
  /// Events since the last call, oldest first.
  std::vector<LoopEvent> take_events();
  /// The DDC controller (mode ddc's), or null without a model.
  const DdcController* ddc() const { return ddc_.get(); }
  /// Issue 12: ticks ddc stepped with a trust gate since start(), and of those, ticks the gate
  /// was closed after the tick.
  long trust_ticks() const { return trust_ticks_; }
  long trust_closed_ticks() const { return trust_closed_ticks_; }
  /// Issue 12: "off", or the ddc online adaptation's counts since the controller's last reset
  /// and its last reason (for the diagnostics).
  std::string adaptation_text() const;

 private:
  control::Controller& controller(Mode mode);
  /// Evaluates the safety supervisor and starts the release ramp when driving stops.
  void refresh(double now_s);
  void reset_control();
  /// The current mode needs what is not there (a model for ddc, data for spc/deepc).
  bool controller_missing() const;
  /// Mode scheduled or active at a tick: the budget is over → idle (kScheduleDone), returns true.
  bool schedule_done(double now_s);
  void push(LoopEvent::Kind kind, std::string text) { events_.push_back({kind, std::move(text)}); }
  /// Counts the gate's ticks and pushes kTrustClosed / kTrustOpened when its state changes.
  void on_trust(const TrustDecision& decision);
  /// Mode active's explorer for the current model (throws control::ControlError).
  std::unique_ptr<ActiveExplorer> make_active() const;

  ControllerParams params_;
  control::Pid1 pid1_;
  control::Pid2 pid2_;
  control::RandomExplorer random_;
  control::ScheduledExplorer scheduled_;
  ScheduledModeParams scheduled_params_;     // for mode active's explorer
  std::unique_ptr<ActiveExplorer> active_;   // mode active's, built from the model at the switch
  std::unique_ptr<DdcController> ddc_;
  std::unique_ptr<control::PredictiveController> spc_, deepc_;
  control::StateEstimator estimator_;
  SafetySupervisor safety_;
  ReleaseRamp ramp_;
  Stopwatch stopwatch_;
  TargetProfile target_;
  Mode mode_ = Mode::kIdle;

  std::optional<double> speed_kmh_;
  std::optional<double> ankle_deg_;
  double last_command_deg_;
  std::optional<double> last_step_s_;  // time of the last controller step since its reset
  std::optional<double> schedule_start_s_;  // mode scheduled: its first step since the reset
  bool driving_ = false;               // the mode's controller commands the pedal
  bool ramp_pending_ = false;          // safety_tick() still has ramp values to send
  std::vector<double> targets_;        // scratch: the target over the horizon
  std::vector<LoopEvent> events_;
  bool trust_closed_ = false;          // the gate's state after the last ddc step (false after a reset)
  long trust_ticks_ = 0, trust_closed_ticks_ = 0;
};

}  // namespace ddc::controller
