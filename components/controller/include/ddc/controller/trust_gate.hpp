#pragma once
/// @file The DDC controller's knowledge of its model's uncertainty (issue 12): a trust gate
/// that blends the optimizer's command towards a safe fallback while the model is unsure at
/// the operating point, and a fallback that needs no tuning of its own — a PI controller
/// acting through the model's steady-state inverse.
///
/// Uncertainty, per tick t (both terms in km/h):
///   u_t = w_spread · rms_k σ_k + w_residual · ρ_t
/// σ_k = the ensemble members' spread of their predictions for the chosen sequence
/// (DdcOptimizer::Solution::spread_kmh); ρ_t = first-order filtered |v_t − ŝ^{(t−k)}_k|, the
/// k-step residual of the prediction the loss used k ticks ago (with the offset estimate the
/// loss added, so a bias the offset removes does not count; what is left is the model's lag or
/// a limit cycle it does not predict).
/// Gate, with hysteresis: closes when u_t > close_above_kmh, opens when u_t < open_below_kmh
/// (< close_above_kmh); while closed the fallback weight w rises by dt / blend_time_s towards
/// 1, while open it falls towards 0; the command sent is (1 − w) u_ddc + w u_fallback.

#include <optional>
#include <span>
#include <vector>

#include "ddc/ddcnet/ensemble.hpp"

namespace ddc::controller {

/// Parameters of the gate and its fallback; enabled = false is the paper (no gate).
struct TrustParams {
  bool enabled = false;
  double close_above_kmh = 1.0;   ///< u above which the gate closes [km/h] (> 0)
  double open_below_kmh = 0.5;    ///< u below which it opens again [km/h] (0 < · < close_above)
  double blend_time_s = 1.0;      ///< w from 0 to 1 (or back) [s] (> 0)
  double spread_weight = 1.0;     ///< w_spread [1] (≥ 0)
  double residual_weight = 1.0;   ///< w_residual [1] (≥ 0)
  int residual_lag_ticks = 10;    ///< k of the k-step residual [ticks] (1..horizon)
  double residual_time_constant_s = 1.0;  ///< τ of the |residual| filter [s] (> 0)
  /// Fallback PI in speed units: v_ref = v* + kp (v* − v) + i, i̇ = ki (v* − v), |i| ≤ i_max;
  /// the command is the model's steady-state command for v_ref, linearised at v*.
  double fallback_kp = 1.0;        ///< [1] (≥ 0)
  double fallback_ki_per_s = 1.0;  ///< [1/s] (≥ 0)
  double fallback_max_integral_kmh = 20.0;  ///< i_max [km/h] (≥ 0)
  /// Throws control::ControlError "ddc.trust.<name> = <value>: must be …".
  void validate() const;
};

/// The model's inputs of the steady state at @p speed_kmh under each constant command of
/// @p commands_deg (one column each): every past and future command c, every past speed v, the
/// ankle at c, no acceleration.
Eigen::MatrixXd steady_state_inputs(const ddcnet::NetworkShape& shape, double speed_kmh,
                                    const Eigen::VectorXd& commands_deg);

/// The command that holds a speed in the model's own steady state: the constant command c
/// for which the model, started at rest at speed v with every history value c and v (and the
/// ankle at c), predicts v at the end of the horizon. Found on a grid over [u_min, u_max]
/// (the first crossing from below), refined between the bracketing grid points; when the
/// model never crosses v, the grid command whose prediction comes closest.
class SteadyStateInverse {
 public:
  SteadyStateInverse(double u_min_deg, double u_max_deg);
  /// c(v) [deg] for @p model. Allocates; called when the target changes, not every tick.
  double command_for(const ddcnet::Ensemble& model, double speed_kmh) const;

 private:
  double u_min_deg_, u_max_deg_;
};

/// What the gate decided at one tick.
struct TrustDecision {
  double uncertainty_kmh = 0;   ///< u_t
  double spread_kmh = 0;        ///< rms_k σ_k
  double residual_kmh = 0;      ///< ρ_t
  bool closed = false;          ///< gate state after this tick
  double fallback_weight = 0;   ///< w after this tick [0, 1]
  double fallback_command_deg = 0;  ///< u_fallback (valid while w > 0)
  double command_deg = 0;       ///< what to send: (1 − w) u_ddc + w u_fallback
};

/// The gate and its fallback; one per DdcController. Not thread-safe.
class TrustGate {
 public:
  /// Validates @p params (throws control::ControlError).
  TrustGate(const TrustParams& params, double u_min_deg, double u_max_deg);

  /// One tick after the optimizer: the measured speed, this tick's target, dt since the last
  /// tick (> 0), the command the optimizer chose, the spread of its prediction, the prediction
  /// the loss used (with the offset) and the command sent at the previous tick. @p model is the
  /// one in use (for the steady-state inverse, recomputed only when the target or model change).
  TrustDecision step(const ddcnet::Ensemble& model, double speed_kmh, double target_kmh, double dt_s,
                     double ddc_command_deg, std::span<const double> spread_kmh,
                     std::span<const double> predicted_in_loss_kmh, double last_command_deg);

  /// Open gate, w = 0, no recorded predictions, fallback integral 0.
  void reset();
  /// The model changed: the steady-state inverse is recomputed at the next closed tick.
  void model_changed() { inverse_target_.reset(); }

  const TrustParams& params() const { return params_; }

 private:
  double fallback(const ddcnet::Ensemble& model, double speed_kmh, double target_kmh, double dt_s,
                  bool just_closed, double last_command_deg);

  TrustParams params_;
  double u_min_deg_, u_max_deg_;
  SteadyStateInverse inverse_;
  // Ring of the last k predictions the loss used: [n mod k] = the n-th tick's ŝ_k.
  std::vector<double> ring_;
  long recorded_ = 0;
  double residual_kmh_ = 0;
  bool closed_ = false;
  double weight_ = 0;
  double integral_kmh_ = 0;
  std::optional<double> inverse_target_;  // the target c_star_ and slope_ belong to
  double c_star_deg_ = 0;
  double slope_deg_per_kmh_ = 0;
};

}  // namespace ddc::controller
