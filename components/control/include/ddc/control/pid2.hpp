#pragma once
/// @file
/// PID2 (DESIGN §5): an incremental controller on the acceleration error.

#include <string_view>

#include "ddc/control/controller.hpp"
#include "ddc/control/tick_interval.hpp"

namespace ddc::control {

/// PID2 parameters. Names in messages carry the prefix "pid2.". Accelerations are in
/// km/h/s throughout (1 m/s² = 3.6 km/h/s), so the gains relate degrees to km/h as in PID1.
/// kp, kd and t_delay_s are PLACEHOLDERS; a tune-pid grid search replaces them.
struct Pid2Params {
  /// Gain on e_a [deg/s per km/h/s] = [deg per km/h] (placeholder).
  double kp = 2.0;
  /// Gain on ė_a [deg per km/h/s] (placeholder).
  double kd = 0.5;
  /// Time in which the velocity error is to be closed: a_target = e_v / t_delay [s]
  /// (placeholder).
  double t_delay_s = 2.0;
  /// u at reset [deg]: the pedal contact angle, so the integral does not first spend seconds
  /// crossing the dead travel.
  double initial_deg = 12.0;
  /// Output limits, which also bound the integral [deg] (DESIGN §5).
  double u_min_deg = 0.0;
  double u_max_deg = 50.0;
  /// t_interval [s]: the dt of the first tick after reset (later ticks use measured time).
  double nominal_period_s = 0.2;

  /// @throws ControlError naming the field and value, e.g. "pid2.t_delay_s = 0: must be > 0".
  void validate() const;
};

/// a_target = (v_target − v) / t_delay, a = ctx.state.accel_mps2 · 3.6, e_a = a_target − a
/// [km/h/s]; u = ∫(kp·e_a + kd·ė_a) dt in velocity form:
///   u_k = clamp(u_{k−1} + kp·e_a,k·dt + kd·(e_a,k − e_a,k−1), u_min, u_max).
/// u is its own integral, so clamping it is the anti-windup: it never winds past a limit and
/// moves off it on the first tick the increment changes sign.
/// - Target: ctx.target_kmh[0]. a is the control-rate difference (v_t − v_{t−1})/t_interval
///   that StateEstimator puts in ControlState (DESIGN §5).
/// - dt: time_s minus the previous tick's; nominal_period_s on the first tick after reset,
///   where e_a,k−1 := e_a,k (no derivative increment).
/// - ctx.last_command_deg is not used: u is the controller's own integral.
class Pid2 final : public Controller {
 public:
  explicit Pid2(const Pid2Params& params = {});  ///< validates
  std::string_view name() const override { return "pid2"; }
  void reset() override;
  double step(const ControlContext& ctx) override;

  /// Run-time parameter change: validates, keeps u and e_a,k−1 (u is re-clamped to the limits).
  void set_params(const Pid2Params& params);
  const Pid2Params& params() const { return params_; }

 private:
  Pid2Params params_;
  TickInterval ticks_;
  double command_deg_ = 0;
  double previous_accel_error_kmhps_ = 0;
};

}  // namespace ddc::control
