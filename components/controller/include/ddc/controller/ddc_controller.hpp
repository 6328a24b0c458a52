#pragma once
/// @file
/// The DDC mode of the controller (DESIGN §5): DDC-Net's optimizer behind the common
/// control::Controller interface, so ddc_experiment and the controller node drive it exactly
/// like PID1, PID2 and Random.

#include <optional>
#include <string_view>
#include <vector>

#include "ddc/control/controller.hpp"
#include "ddc/control/tick_interval.hpp"
#include "ddc/controller/trust_gate.hpp"
#include "ddc/ddcnet/adapt.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/offset_estimator.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/state_history.hpp"

namespace ddc::controller {

/// Beyond the paper (issue 12 item 4, default off): fast online adaptation of the model in use
/// during a run (ddcnet/adapt.hpp). Every period_s of controller time, on the rows this
/// controller has stepped through (state, history and the command sent), the newest holdout_s
/// are held out and the older rows of the newest window_s train a few bounded gradient steps
/// from the current weights; the update is used only if it predicts the held-out rows better.
/// reset() goes back to the model given at construction or set_model() (each run starts from
/// the trained model).
struct AdaptParams {
  bool enabled = false;
  double period_s = 1.0;    ///< controller time between updates [s] (> 0)
  double window_s = 15.0;   ///< newest rows an update uses, training and held-out [s] (> holdout_s)
  double holdout_s = 3.0;   ///< newest rows held out to validate the update [s] (> 0)
  int min_known_steps = 3;  ///< a window counts with at least this many known target steps (1..horizon)
  int min_windows = 5;      ///< fewer training or held-out windows → no update [windows] (≥ 1)
  ddcnet::AdaptOptions options;  ///< steps, step size, step bound, acceptance margin
  /// Throws control::ControlError "ddc.adapt.<name> = <value>: must be …".
  void validate() const;
};

/// What the online adaptation did since the last reset().
struct AdaptationStats {
  long attempts = 0;   ///< updates trained and validated
  long accepted = 0;   ///< of those, used
  long skipped = 0;    ///< due, but too few windows (a run's first seconds, after a gap)
  std::string last;    ///< the last attempt's reason (ddcnet::AdaptResult::reason), or ""
};

/// Everything the DDC mode is configured with.
struct DdcParams {
  ddcnet::OptimizerParams optimizer;  ///< the control step; defaults are the paper's
  /// Beyond the paper (default off): add the model's estimated bias (ddcnet::OffsetEstimator)
  /// to its predictions in the loss, so a steady model error does not leave a steady
  /// tracking error.
  bool offset_correction = false;
  ddcnet::OffsetParams offset;    ///< the estimator, when offset_correction
  /// Beyond the paper (0 = off, the paper's step target): the loss tracks a reference
  /// trajectory that starts at the measured speed and approaches the target with this time
  /// constant [s], r_k = v*_k + (v_t − v*_k) · exp(−(k+1) · nominal_period_s / τ) — the
  /// reference trajectory of predictive functional control. A step target asks the model for
  /// the fastest rise it believes in; with a delayed, ramped drivetrain the optimum is then
  /// bang-bang (full pedal, release at the last moment), and any timing error of the model
  /// overshoots. ≥ 0.
  double reference_time_constant_s = 0;
  double nominal_period_s = 0.2;  ///< t_interval [s]: the dt of the first tick after reset
  /// Beyond the paper (issue 12, default off): the trust gate that blends towards a PI through
  /// the model's steady-state inverse while the model is unsure (trust_gate.hpp).
  TrustParams trust;
  /// Beyond the paper (issue 12, default off): fast online adaptation (AdaptParams).
  AdaptParams adapt;
};

/// Runs ddcnet::DdcOptimizer once per tick on the measured state and the target profile and
/// sends the first optimized command u_{t+1}.
///
/// - State vector, in the model's order: (speed_kmh, accel_mps2, ankle_deg, ankle_vel_dps),
///   then — for a model trained with a richer state (NetworkShape::state_layout) — the last K
///   commands sent and M speeds measured, newest first, kept by a ddcnet::StateHistory exactly
///   as the trainer built its windows. Before the first tick's history exists it is padded
///   with ctx.last_command_deg of that tick (the foot's starting command).
/// - Target: ctx.target_kmh[k] is the target at tick t+k+1, i.e. the one for prediction
///   s_{t+k+1}. One value means constant; a shorter profile than the horizon holds its last
///   value; a longer one is cut to the horizon.
/// - Models must have command_dim 1 and output_dim 1, and state_dim 4 + K + M (any horizon,
///   hidden widths, output mode).
/// - Not thread-safe: step() and set_model() must come from one thread (or be serialized).
class DdcController final : public control::Controller {
 public:
  /// Everything the last step() optimized, for status messages and logging.
  struct Solution {
    std::vector<double> commands_deg;   ///< u_{t+1..t+N} [deg]; [0] was sent
    std::vector<double> predicted_kmh;  ///< s_{t+1..t+N} the model predicts for them [km/h], without the offset
    std::vector<double> reference_kmh;  ///< s*_{t+1..t+N} the loss tracked [km/h]: the target profile, or the reference trajectory
    double offset_kmh = 0;              ///< offset added to the predictions in the loss [km/h] (0 when off)
    double loss = 0;                    ///< tracking + smoothness loss of that sequence
    bool valid = false;                 ///< false until the first step() after construction/reset()
    /// Issue 12: the members' spread for the chosen sequence (horizon values, 0 for one
    /// network) and what the trust gate made of it (all zero / open without a gate).
    std::vector<double> spread_kmh;
    TrustDecision trust;
    double optimizer_command_deg = 0;   ///< what the optimizer chose; the gate may blend it
  };

  /// @throws control::ControlError if the model's shape does not fit (see above);
  ///         ddcnet::DdcNetError for bad optimizer or offset parameters.
  DdcController(const ddcnet::Model& model, const DdcParams& params);
  /// Beyond the paper: the optimizer uses the mean prediction of an ensemble (PETS style,
  /// ddcnet::Ensemble); a one-member ensemble is exactly the single model.
  DdcController(const ddcnet::Ensemble& ensemble, const DdcParams& params);

  std::string_view name() const override { return "ddc"; }
  /// Next step() is a first step again: random constant fill with the optimizer's generator
  /// restarted from its seed (as Controller::reset() promises), history and offset cleared,
  /// the last solution invalid.
  void reset() override;
  /// @throws control::ControlError for non-finite state/target, an empty target or a tick
  ///         time that does not increase.
  double step(const control::ControlContext& ctx) override;

  /// Hot swap between steps: the next step() uses @p model, keeping the warm start when the
  /// horizon is unchanged (and the history when the state layout is). @throws
  /// control::ControlError (and keeps the old model) if the shape does not fit.
  void set_model(const ddcnet::Model& model);
  /// As set_model(Model), for an ensemble.
  void set_model(const ddcnet::Ensemble& ensemble);
  /// Members of the model in use (1 = a single network).
  int ensemble_size() const { return model_.size(); }

  const Solution& last_solution() const { return solution_; }
  /// The parameters this controller was built with.
  const DdcParams& params() const { return params_; }
  /// Issue 12: a trust gate is on (ddc.trust.enabled).
  bool trust_enabled() const { return trust_.has_value(); }
  /// Issue 12: the online adaptation since the last reset() (all 0 when off).
  const AdaptationStats& adaptation() const { return adaptation_; }
  /// The model the optimizer uses now (with adaptation: possibly an adapted one).
  const ddcnet::Ensemble& model() const { return model_; }
  /// N of the current model [ticks].
  int horizon() const { return model_.shape().horizon; }
  /// The state the current model takes: 4 measured values, then its history.
  const ddcnet::StateLayout& state_layout() const { return model_.shape().state_layout; }

 private:
  /// @p model if this controller can drive it; else throws control::ControlError.
  static const ddcnet::Ensemble& checked(const ddcnet::Ensemble& model, std::string_view what);
  /// ctx.target_kmh as the optimizer wants it: 1 value, or exactly horizon() values; with a
  /// reference time constant, the reference trajectory from @p speed_kmh towards it.
  std::span<const double> target_profile(std::span<const double> target_kmh, double speed_kmh);

  // The current model and the params are kept so reset() can rebuild the optimizer: its own
  // reset() forgets the warm start but does not restart the generator.
  /// Online adaptation after the tick's command (params_.adapt.enabled).
  void adapt_if_due(double time_s);

  ddcnet::Ensemble model_;  // one member = the paper's single model
  ddcnet::Ensemble base_model_;  // the model reset() returns to (adaptation changes model_)
  DdcParams params_;
  ddcnet::DdcOptimizer optimizer_;
  ddcnet::StateHistory history_;
  std::optional<ddcnet::OffsetEstimator> offset_;
  std::optional<TrustGate> trust_;
  std::vector<double> in_loss_buffer_;  // horizon(): prediction + offset, for the gate
  control::TickInterval ticks_{"ddc"};
  std::vector<double> target_buffer_;  // horizon(), for profiles shorter than the horizon
  Solution solution_;
  std::vector<ddcnet::StreamRow> rows_;  // adaptation: the rows stepped through, newest last
  std::optional<double> last_adapt_s_;   // time of the last due update
  AdaptationStats adaptation_;
};

}  // namespace ddc::controller
