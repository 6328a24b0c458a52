#pragma once
/// @file
/// The physical elements the Plant is assembled from (DESIGN §6). Each is a small value type
/// advanced by the Plant once per fixed step; none allocates after construction.

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "ddc/plant/geometry.hpp"
#include "ddc/plant/params.hpp"

namespace ddc::plant {

/// Rate-independent (Dahl) friction direction z ∈ [−1, 1]: dz/ds = (sgn(ds) − z) / length.
/// z follows the direction of sliding and reverses over a sliding distance of a few `length`,
/// whatever the speed — the lost-motion hysteresis of wire routing and pedal pivots.
class DahlFriction {
 public:
  explicit DahlFriction(double length) : length_(length) {}
  /// Advances by the sliding increment `ds` (same unit as `length`). Implicit Euler in s, so z
  /// stays in [−1, 1] for any step.
  void slide(double ds) {
    const double a = (ds >= 0 ? ds : -ds) / length_;
    const double target = ds >= 0 ? 1.0 : -1.0;
    z_ = target - (target - z_) / (1.0 + a);
  }
  double z() const { return z_; }
  void reset() { z_ = 0; }

 private:
  double length_;
  double z_ = 0;
};

/// One muscle: a winch holding wound (free) length λ, a Dyneema wire with stretch δ = l(θ) − λ,
/// routed with capstan friction to the ankle, plus the winch motor's temperature.
class MuscleUnit {
 public:
  /// @param geometry the plant's true path; @param free_length_m initial λ (also the command).
  MuscleUnit(const MuscleParams& params, const MuscleGeometry& geometry, double angle_rad,
             double free_length_m, double dt);

  void set_command(double length_m) { command_m_ = length_m; }

  /// Tension and torque at the current ankle state; call once per step before advance().
  /// Returns the torque on the ankle [N m] (+ = plantar flexion).
  double update_force(double angle_rad, double vel_rad_s);
  /// Moves the winch toward its command (lag + speed limit) and updates the motor temperature.
  void advance();

  double free_length_m() const { return free_length_m_; }
  double path_length_m() const { return path_length_m_; }
  double stretch_m() const { return path_length_m_ - free_length_m_; }
  double tension_n() const { return tension_n_; }              ///< at the winch (load cell)
  double joint_tension_n() const { return joint_tension_n_; }  ///< at the ankle, after routing friction
  double temperature_c() const { return temperature_c_; }
  const MuscleGeometry& geometry() const { return geometry_; }

 private:
  double steady_temperature_c() const;

  MuscleParams params_;
  MuscleGeometry geometry_;
  double dt_;
  double winch_alpha_;    // exact first-order-lag factor 1 − exp(−dt/τ)
  double thermal_alpha_;  // same for the motor temperature
  double command_m_;
  double free_length_m_;
  double free_length_rate_m_s_ = 0;
  double path_length_m_;
  double slide_ref_m_;  // mean of path and free length at the previous step
  DahlFriction routing_;
  double tension_n_ = 0;
  double joint_tension_n_ = 0;
  double temperature_c_ = 0;
};

/// Accelerator pedal seen from the ankle. Past the contact angle the sole and pad compress over
/// pad_deg while the contact force rises to the return-spring preload; then the stroke follows
/// the foot, against preload + stiffness × stroke ± Dahl friction, up to a floor stop.
class Pedal {
 public:
  explicit Pedal(const PedalParams& params);
  /// Torque the pedal pushes back on the ankle [N m] (≥ 0, opposes plantar flexion).
  double update_torque(double angle_rad, double vel_rad_s);
  /// E-stop release: a solenoid drops the pad clear of the sole and the return spring takes the
  /// pedal to rest, so the pedal pushes nothing and the APS reads 0 until re-engaged.
  void set_released(bool released);
  bool released() const { return released_; }
  double stroke_fraction() const { return stroke_rad_ / travel_rad_; }  ///< 0..1 of travel
  /// What the accelerator position sensor reports: 0 in its dead zone, then linear to 1.
  double aps() const;

 private:
  PedalParams params_;
  double contact_rad_, pad_rad_, travel_rad_, friction_len_rad_;
  DahlFriction friction_;
  double stroke_rad_ = 0;
  bool released_ = false;
};

/// COMS on a free roller: accelerator map → transport delay → governor / regen → tip-in ramp →
/// first-order motor lag → wheels + rollers as one inertia J with rolling and viscous loss:
///   J ω̇ = τ_motor − τ_roll − c ω,  ω ≥ 0  (steady ω = (τ − τ_roll)/c, time constant J/c).
/// The delay is a ring buffer of round(delay/dt) steps; the governor fades positive torque
/// linearly to 0 over the last governor_band_kmh below governor_kmh; at map zero the motor
/// regenerates, fading linearly to 0 below regen_fade_kmh.
class Drivetrain {
 public:
  Drivetrain(const ComsParams& params, double dt);
  /// Torque demand [N m] the accelerator map asks for at APS `aps` (0..1).
  double map_torque_nm(double aps) const;
  void step(double aps);
  double speed_rad_s() const { return speed_rad_s_; }
  double speed_kmh() const { return speed_rad_s_ * params_.wheel_radius * 3.6; }
  double motor_torque_nm() const { return torque_nm_; }
  double demand_nm() const { return demand_nm_; }  ///< map output this step, before the delay

 private:
  ComsParams params_;
  double dt_;
  double lag_alpha_;
  std::vector<double> delay_line_;  // demand history, one slot per step of delay
  std::size_t delay_index_ = 0;
  double demand_nm_ = 0;
  double ramped_nm_ = 0;  // torque command after the tip-in rate limit
  double torque_nm_ = 0;
  double speed_rad_s_ = 0;
};

/// The ECU's wheel speed as sent on CAN: moving average of the true speed over speed_avg_s,
/// noise, quantization, 0 below the minimum detectable speed; a new frame every 1/can_rate_hz.
class WheelSpeedSensor {
 public:
  WheelSpeedSensor(const SensorParams& sensors, const SimParams& sim);
  /// Feeds this step's true speed; returns true when a new frame was produced.
  bool step(double true_speed_kmh, std::mt19937_64& rng);
  double reported_kmh() const { return reported_kmh_; }
  std::uint32_t frame_seq() const { return frame_seq_; }

 private:
  SensorParams params_;
  std::vector<double> window_kmh_;
  std::size_t window_index_ = 0;
  std::size_t frame_period_steps_;
  std::size_t steps_to_frame_;
  std::normal_distribution<double> noise_;  // N(0, 1), scaled by speed_noise_kmh
  double reported_kmh_ = 0;
  std::uint32_t frame_seq_ = 0;
};

}  // namespace ddc::plant
