#pragma once
/// @file Offset-free correction of DDC-Net (DESIGN §5 "Beyond the paper"): a trained model's
/// steady bias (0.5–3 km/h in the reference study) leaves a steady tracking error the paper's
/// loss never sees. This estimates that bias from the model's own prediction error and hands
/// the optimizer an offset to add to every prediction in its loss
/// (DdcOptimizer::solve(state, target, offset_kmh)).
///
/// Per control tick t, before the solve:
///   r_t = v_t − ŝ_t,  ŝ_t = the prediction of v_t the solve at tick t−k made (k-step residual)
///   d_t = clamp(d_{t−1} + dt/(τ + dt) · (r_t − d_{t−1}), ±d_max)    first-order filter
///   i_t = clamp(i_{t−1} + k_i · (v*_t − v_t) · dt, ±i_max)          optional integral
///         (only while |v*_t − v_t| ≤ integrate_within_fraction · |v*_t| when that is > 0)
///   offset_t = d_t − i_t
/// d converges to a constant model bias b (the model predicts b too low → d = b, the optimizer
/// then makes ŝ + b = v*). The filter is itself an integral of the corrected residual
/// v − (ŝ + d) with gain 1/(τ + dt), so a second integral on the residual would add nothing;
/// the alternative integral therefore acts on the tracking error itself, so it also removes
/// a steady error the residual cannot explain (optimizer resolution, smoothness term); it
/// shifts the offset down when the car is too slow, which the optimizer answers with more
/// command. The clamps are the anti-windup: neither term grows past its bound. τ is a trade:
/// the study saw a fast filter pass acceleration transients through (50–140 % overshoot).
///
/// Per horizon step (per_step = true): a model's error grows along the horizon (here 0.3 km/h
/// at 1 step, 1–1.7 km/h at 30 steps on the failing seeds: it predicts a car still speeding
/// up at a command that holds it), which one offset from one lag cannot represent. Then each
/// step k = 1..N gets its own filtered k-step residual,
///   r_{k,t} = v_t − ŝ^{(t−k)}_k,  d_{k,t} = clamp(d_{k,t−1} + dt/(τ + dt) · (r_{k,t} − d_{k,t−1}), ±d_max),
/// where ŝ^{(t−k)}_k is what the solve at tick t−k predicted for tick t; the optimizer gets
/// d_k − i for prediction s_{t+k} (offsets_kmh()). d_k starts to move k ticks after the first
/// recorded prediction. prediction_lag_ticks is not used in this mode.

#include <span>
#include <vector>

namespace ddc::ddcnet {

/// Parameters; the defaults turn the integral off.
struct OffsetParams {
  double time_constant_s = 2.0;   ///< τ of the residual filter [s] (> 0)
  double max_offset_kmh = 3.0;    ///< d_max: |d| ≤ d_max [km/h] (≥ 0)
  int prediction_lag_ticks = 1;   ///< k: residual against the k-step prediction (≥ 1)
  double ki_per_s = 0;            ///< k_i of the integral on v* − v [1/s] (≥ 0; 0 = off)
  double max_integral_kmh = 2.0;  ///< i_max: |i| ≤ i_max [km/h] (≥ 0)
  /// Conditional integration (anti-windup during the rise): the integral moves only while
  /// |v* − v| ≤ this fraction of |v*|, so the seconds from rest to near the target do not
  /// charge it; 0 = always integrate (≥ 0).
  double integrate_within_fraction = 0;
  /// One offset per horizon step from the k-step residuals (see the file comment); false =
  /// one offset from the prediction_lag_ticks-step residual for every step.
  bool per_step = false;
  /// Throws DdcNetError "offset: <name> = <value>: must be ...".
  void validate() const;
};

class OffsetEstimator {
 public:
  explicit OffsetEstimator(const OffsetParams& params = {});  ///< validates

  /// Tick t, before the solve: measured speed, this tick's target, time since the previous
  /// tick (> 0). Updates d (once k predictions are recorded) and i. Returns offset_kmh().
  /// Throws DdcNetError on non-finite input or dt_s ≤ 0 (state unchanged).
  double update(double measured_kmh, double target_kmh, double dt_s);

  /// Tick t, after the solve: the model's predictions s_{t+1..} of the chosen sequence
  /// (DdcOptimizer::Solution::predicted_kmh, ≥ k values, without the offset). In per_step
  /// mode the first call fixes the horizon N (the only allocation); a call with another
  /// length (a hot-swapped model with another horizon) restarts the estimate at that length.
  void record_prediction(std::span<const double> predicted_kmh);

  /// Per-step mode: d_k − i for k = 1..N (empty before the first recorded prediction).
  /// Otherwise one value, offset_kmh(). Valid until the next call of a non-const member.
  std::span<const double> offsets_kmh();

  double disturbance_kmh() const { return disturbance_kmh_; }  ///< d [km/h]
  double integral_kmh() const { return integral_kmh_; }        ///< i [km/h]
  /// d − i: add to every model prediction in the loss [km/h] (per-step mode: d_1 − i).
  double offset_kmh() const { return disturbance_kmh_ - integral_kmh_; }

  /// d = i = 0 and no recorded predictions.
  void reset();
  const OffsetParams& params() const { return params_; }

 private:
  OffsetParams params_;
  std::vector<double>
      predictions_kmh_;  // ring of k: [n mod k] = ŝ the n-th solve made for tick n+k
  long recorded_ = 0;
  // Per-step mode: ring of N solves' prediction vectors, row-major ([slot · N + k − 1] =
  // ŝ_k of the solve in that slot), the per-step estimates d_k and the offsets handed out.
  int horizon_ = 0;
  std::vector<double> step_predictions_kmh_;
  std::vector<double> step_disturbance_kmh_;
  std::vector<double> step_offsets_kmh_;
  double scalar_offset_kmh_ = 0;  // offsets_kmh()'s storage in the scalar mode
  double disturbance_kmh_ = 0;
  double integral_kmh_ = 0;
};

}  // namespace ddc::ddcnet
