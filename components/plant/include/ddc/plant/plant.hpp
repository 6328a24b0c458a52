#pragma once
/// @file
/// The simulated Musashi ankle pressing the COMS accelerator on a free roller (DESIGN §6).
///
/// Ankle pitch θ (+ = plantar flexion, pressing):
///   I θ̈ = τ_muscles − τ_pedal − b θ̇ − τ_c tanh(θ̇/ε) + τ_limits,
/// integrated with semi-implicit Euler at sim.dt, no substeps. With k_w = 55 kN/m the three taut
/// wires give the 0.02 kg m² foot k ≈ Σ k_w r² ≈ 305 N m/rad, ω ≈ 125 rad/s (20 Hz), ω·dt ≈ 0.12
/// at 1 kHz; the worst case (wires at full routing friction, a joint stop and the pedal floor
/// stop all engaged) is ω ≈ 275 rad/s, ω·dt ≈ 0.27 — far inside the method's bound of 2, with
/// a frequency error of (ω dt)²/24 < 0.4 %. The wire masses are negligible, so there is no
/// faster mode. validate() rejects a dt with ω·dt ≥ 0.5 or b·dt/I ≥ 1. Semi-implicit Euler
/// also conserves the oscillator's energy on average, so the lightly damped wire mode neither
/// gains nor loses energy numerically.
///
/// At t = 0 the foot rests on the pedal at pedal.contact_deg with zero pad force, the wires
/// pretensioned and the torques balanced, θ̇ = 0: the state is a static equilibrium, so nothing
/// moves until a command changes.

#include <array>
#include <cstdint>
#include <random>

#include "ddc/plant/elements.hpp"
#include "ddc/plant/geometry.hpp"
#include "ddc/plant/params.hpp"

namespace ddc::plant {

/// What the real hardware would report.
struct Sensors {
  double wheel_speed_kmh = 0;       ///< ECU speed, updated at sim.can_rate_hz
  std::uint32_t speed_frame_seq = 0;  ///< +1 per speed frame (0 before the first)
  double accel_pedal = 0;           ///< APS 0..1, with its dead zone
  double motor_torque_nm = 0;       ///< inverter-reported motor torque
  double joint_encoder_deg = 0;     ///< ankle angle, noisy, quantized to 360°/2^bits
  std::array<double, kMuscleCount> muscle_length_m{};      ///< winch free length λ (winch encoder)
  std::array<double, kMuscleCount> muscle_tension_n{};     ///< load cell at the winch, noisy
  /// Winch motor winding: one first-order thermal node driven by copper loss ∝ tension²
  /// (deliberately simple: no housing node, no resistance change with temperature).
  std::array<double, kMuscleCount> motor_temperature_c{};
};

/// The simulation's ground truth (not available on the real robot).
struct Truth {
  double ankle_deg = 0;
  double ankle_vel_dps = 0;
  double pedal_stroke = 0;        ///< fraction of pedal travel 0..1
  double speed_kmh = 0;           ///< true wheel speed
  double motor_torque_nm = 0;
  double torque_demand_nm = 0;    ///< accelerator map output, before delay and ramp
  double muscle_torque_nm = 0;    ///< sum of muscle torques on the ankle (+ plantar)
  double pedal_torque_nm = 0;     ///< pedal push-back on the ankle (≥ 0)
  bool pedal_released = false;    ///< e-stop release engaged
  std::array<double, kMuscleCount> path_length_m{};    ///< true l_k(θ)
  std::array<double, kMuscleCount> stretch_m{};        ///< δ_k = l_k − λ_k
  std::array<double, kMuscleCount> winch_tension_n{};  ///< wire tension at the winch (noise-free load cell)
  std::array<double, kMuscleCount> joint_tension_n{};  ///< tension arriving at the ankle
};

class Plant {
 public:
  /// Validates `params` (PlantConfigError if invalid) and sets the equilibrium start state.
  /// All noise comes from one std::mt19937_64 seeded with `seed`: same seed, same trajectory.
  Plant(const PlantParams& params, std::uint64_t seed);

  /// Winch targets λ* [m] (free lengths; the adapter sends table(θ) − pretension). Held until
  /// the next call; before the first call the winches hold their start lengths.
  void set_muscle_command(const std::array<double, kMuscleCount>& length_m);
  /// true: the e-stop releases the pedal (see Pedal::set_released); false re-engages it.
  void set_pedal_estop(bool released);
  /// Advances one fixed step of sim.dt. Allocation-free.
  void step();

  double time_s() const { return static_cast<double>(steps_) * params_.sim.dt; }
  const Sensors& sensors() const { return sensors_; }
  const Truth& truth() const { return truth_; }
  const PlantParams& params() const { return params_; }
  /// The winch lengths held at t = 0 (the equilibrium start command) [m].
  const std::array<double, kMuscleCount>& initial_command_m() const { return initial_command_m_; }

 private:
  void update_sensors();
  void update_truth();

  PlantParams params_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_noise_;  // N(0, 1), scaled per sensor (σ may be 0)
  double angle_rad_ = 0;
  double vel_rad_s_ = 0;
  double muscle_torque_nm_ = 0;
  double pedal_torque_nm_ = 0;
  std::array<MuscleUnit, kMuscleCount> muscles_;
  Pedal pedal_;
  Drivetrain drivetrain_;
  WheelSpeedSensor speed_sensor_;
  std::array<double, kMuscleCount> initial_command_m_{};
  std::uint64_t steps_ = 0;
  Sensors sensors_;
  Truth truth_;
};

}  // namespace ddc::plant
