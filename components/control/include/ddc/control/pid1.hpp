#pragma once
/// @file
/// PID1 (DESIGN §5): PID on the velocity error, output = ankle pitch target.

#include <string_view>

#include "ddc/control/controller.hpp"
#include "ddc/control/tick_interval.hpp"

namespace ddc::control {

/// PID1 parameters. Names in messages carry the prefix "pid1.".
/// The gains are PLACEHOLDERS, a plausible start for the reference plant (pedal contact at
/// 12°, roughly 20–25° to hold 5 km/h); a tune-pid grid search replaces them.
struct Pid1Params {
  /// Proportional gain [deg per km/h] (placeholder).
  double kp = 2.0;
  /// Integral gain [deg per km/h·s] (placeholder).
  double ki = 0.5;
  /// Derivative gain [deg per km/h/s] (placeholder; 0 = PI); acts on −dv/dt.
  double kd = 0.0;
  /// Constant bias added to the output [deg]: the pedal contact angle of the reference plant.
  double offset_deg = 12.0;
  /// First-order low-pass time constant of dv/dt [s]; 0 = unfiltered. Starting value: two
  /// ticks (raw dv/dt from 0.04 km/h rms speed noise is ~0.3 km/h/s rms at 5 Hz).
  double derivative_tau_s = 0.4;
  /// Output limits [deg] (DESIGN §5).
  double u_min_deg = 0.0;
  double u_max_deg = 50.0;
  /// Max |u − ctx.last_command_deg| / dt [deg/s]; 0 = off.
  double slew_rate_dps = 0.0;
  /// t_interval [s]: the dt of the first tick after reset (later ticks use measured time).
  double nominal_period_s = 0.2;

  /// @throws ControlError naming the field and value, e.g. "pid1.kp = -1: must be >= 0".
  void validate() const;
};

/// u = offset + kp·e + ki·∫e dt − kd·(dv/dt)_filtered, e = v_target − v [km/h],
/// clamped to [u_min, u_max] after an optional slew limit around ctx.last_command_deg.
///
/// - Target: ctx.target_kmh[0], the target at the tick the command takes effect.
/// - dt: time_s minus the previous tick's; nominal_period_s on the first tick after reset.
/// - Derivative on measurement (dv/dt from successive speeds, 0 on the first tick), so a
///   target step gives no derivative kick; low-passed with derivative_tau_s (backward Euler).
/// - Anti-windup by conditional integration (clamping): when this tick's increment ki·e·dt
///   would push the output into a limit (range or slew), the integral moves only as far as
///   puts the output on that limit — never past it, never against the increment. So the
///   integral does not grow while the output sits at a limit, and the output leaves the limit
///   on the first tick the error reverses. The integral is stored in degrees (ki folded in),
///   so set_params() with a new ki does not bump the output.
class Pid1 final : public Controller {
 public:
  explicit Pid1(const Pid1Params& params = {});  ///< validates
  std::string_view name() const override { return "pid1"; }
  void reset() override;
  double step(const ControlContext& ctx) override;

  /// Run-time parameter change: validates, keeps the integral and filter state.
  void set_params(const Pid1Params& params);
  const Pid1Params& params() const { return params_; }
  /// ki·∫e dt accumulated so far [deg].
  double integral_deg() const { return integral_deg_; }

 private:
  double limit(double u_deg, double last_command_deg, double dt_s) const;

  Pid1Params params_;
  TickInterval ticks_;
  double integral_deg_ = 0;
  double previous_speed_kmh_ = 0;
  double speed_rate_kmhps_ = 0;  ///< low-passed dv/dt [km/h/s]
};

}  // namespace ddc::control
