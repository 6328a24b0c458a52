#include "ddc/plant/plant.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace ddc::plant {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

const PlantParams& validated(const PlantParams& params) {
  validate(params);
  return params;
}

/// Winches at the start: every wire pretensioned, the foot at the pedal contact angle and the
/// true (not nominal) muscle torques balanced, so the start is a static equilibrium. Plantar
/// flexors get their nominal pretension stretch; the dorsiflexors' stretch is scaled by one
/// common factor to cancel the plantar torque. With zero body-image error and the balanced
/// pretension of config/plant.yaml the factor is 1 (the adapter's own command).
std::array<MuscleUnit, kMuscleCount> start_muscles(const PlantParams& p, double angle_rad) {
  std::array<MuscleGeometry, kMuscleCount> geometry{};
  double plantar_nm = 0;
  double dorsi_nm = 0;
  for (int k = 0; k < kMuscleCount; ++k) {
    geometry[static_cast<std::size_t>(k)] = true_geometry(p, k);
    const double torque_per_stretch =
        geometry[static_cast<std::size_t>(k)].moment_arm_m(angle_rad) * p.muscles.k_wire *
        p.muscles.pretension[static_cast<std::size_t>(k)];
    (p.muscles.sign[static_cast<std::size_t>(k)] < 0 ? plantar_nm : dorsi_nm) += torque_per_stretch;
  }
  const double dorsi_scale = plantar_nm / dorsi_nm;

  auto make = [&](std::size_t k) {
    const double stretch_m = p.muscles.pretension[k] * (p.muscles.sign[k] > 0 ? dorsi_scale : 1.0);
    if (p.muscles.k_wire * stretch_m > p.muscles.t_max) {
      throw PlantConfigError("muscles.pretension[" + std::to_string(k) + "]: balanced start tension " +
                             std::to_string(p.muscles.k_wire * stretch_m) + " N of " +
                             std::string(kMuscleNames[k]) + " exceeds muscles.t_max = " +
                             std::to_string(p.muscles.t_max) + " N");
    }
    return MuscleUnit(p.muscles, geometry[k], angle_rad, geometry[k].path_length_m(angle_rad) - stretch_m,
                      p.sim.dt);
  };
  return {make(0), make(1), make(2)};
}

}  // namespace

Plant::Plant(const PlantParams& params, std::uint64_t seed)
    : params_(validated(params)),
      rng_(seed),
      angle_rad_(params.pedal.contact_deg * kDegToRad),
      muscles_(start_muscles(params, params.pedal.contact_deg * kDegToRad)),
      pedal_(params.pedal),
      drivetrain_(params.coms, params.sim.dt),
      speed_sensor_(params.sensors, params.sim) {
  static_assert(kMuscleCount == 3, "start_muscles() builds exactly three units");
  for (std::size_t k = 0; k < muscles_.size(); ++k) {
    initial_command_m_[k] = muscles_[k].free_length_m();
    muscle_torque_nm_ += muscles_[k].update_force(angle_rad_, vel_rad_s_);
  }
  pedal_torque_nm_ = pedal_.update_torque(angle_rad_, vel_rad_s_);
  update_truth();
  update_sensors();
}

void Plant::set_muscle_command(const std::array<double, kMuscleCount>& length_m) {
  for (std::size_t k = 0; k < muscles_.size(); ++k) muscles_[k].set_command(length_m[k]);
}

void Plant::set_pedal_estop(bool released) { pedal_.set_released(released); }

void Plant::step() {
  const AnkleParams& a = params_.ankle;
  const double dt = params_.sim.dt;

  // Forces at the state at the start of the step.
  muscle_torque_nm_ = 0;
  for (MuscleUnit& m : muscles_) muscle_torque_nm_ += m.update_force(angle_rad_, vel_rad_s_);
  pedal_torque_nm_ = pedal_.update_torque(angle_rad_, vel_rad_s_);
  double limit_nm = 0;
  if (const double over = angle_rad_ - a.limit_max_deg * kDegToRad; over > 0) {
    limit_nm = -a.limit_stiffness * over - a.limit_damping * vel_rad_s_;
  } else if (const double under = a.limit_min_deg * kDegToRad - angle_rad_; under > 0) {
    limit_nm = a.limit_stiffness * under - a.limit_damping * vel_rad_s_;
  }
  const double friction_nm = a.damping * vel_rad_s_ + a.coulomb * std::tanh(vel_rad_s_ / a.coulomb_eps);
  const double accel = (muscle_torque_nm_ - pedal_torque_nm_ - friction_nm + limit_nm) / a.inertia;

  // Semi-implicit (symplectic) Euler: velocity first, position with the new velocity.
  vel_rad_s_ += accel * dt;
  angle_rad_ += vel_rad_s_ * dt;

  for (MuscleUnit& m : muscles_) m.advance();
  drivetrain_.step(pedal_.aps());
  speed_sensor_.step(drivetrain_.speed_kmh(), rng_);
  ++steps_;
  update_truth();
  update_sensors();
}

void Plant::update_truth() {
  truth_.ankle_deg = angle_rad_ * kRadToDeg;
  truth_.ankle_vel_dps = vel_rad_s_ * kRadToDeg;
  truth_.pedal_stroke = pedal_.stroke_fraction();
  truth_.speed_kmh = drivetrain_.speed_kmh();
  truth_.motor_torque_nm = drivetrain_.motor_torque_nm();
  truth_.torque_demand_nm = drivetrain_.demand_nm();
  truth_.muscle_torque_nm = muscle_torque_nm_;
  truth_.pedal_torque_nm = pedal_torque_nm_;
  truth_.pedal_released = pedal_.released();
  for (std::size_t k = 0; k < muscles_.size(); ++k) {
    truth_.path_length_m[k] = muscles_[k].path_length_m();
    truth_.stretch_m[k] = muscles_[k].stretch_m();
    truth_.winch_tension_n[k] = muscles_[k].tension_n();
    truth_.joint_tension_n[k] = muscles_[k].joint_tension_n();
  }
}

void Plant::update_sensors() {
  const SensorParams& s = params_.sensors;
  sensors_.wheel_speed_kmh = speed_sensor_.reported_kmh();
  sensors_.speed_frame_seq = speed_sensor_.frame_seq();
  sensors_.accel_pedal = pedal_.aps();
  sensors_.motor_torque_nm = drivetrain_.motor_torque_nm();
  const double encoder_step_deg = 360.0 / std::ldexp(1.0, s.encoder_bits);
  const double noisy_deg = truth_.ankle_deg + s.encoder_noise_deg * unit_noise_(rng_);
  sensors_.joint_encoder_deg = std::round(noisy_deg / encoder_step_deg) * encoder_step_deg;
  for (std::size_t k = 0; k < muscles_.size(); ++k) {
    sensors_.muscle_length_m[k] = muscles_[k].free_length_m();
    sensors_.muscle_tension_n[k] = muscles_[k].tension_n() + s.tension_noise_n * unit_noise_(rng_);
    sensors_.motor_temperature_c[k] = muscles_[k].temperature_c();
  }
}

}  // namespace ddc::plant
