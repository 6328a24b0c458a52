#include "ddc/plant/elements.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace ddc::plant {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Exact discretization of a first-order lag with time constant tau over one step dt.
double lag_factor(double dt, double tau) { return 1.0 - std::exp(-dt / tau); }

}  // namespace

// ---- MuscleUnit ---------------------------------------------------------------------------

MuscleUnit::MuscleUnit(const MuscleParams& params, const MuscleGeometry& geometry, double angle_rad,
                       double free_length_m, double dt)
    : params_(params),
      geometry_(geometry),
      dt_(dt),
      winch_alpha_(lag_factor(dt, params.winch_tau)),
      thermal_alpha_(lag_factor(dt, params.motor_thermal_tau)),
      command_m_(free_length_m),
      free_length_m_(free_length_m),
      path_length_m_(geometry.path_length_m(angle_rad)),
      slide_ref_m_(0.5 * (path_length_m_ + free_length_m)),
      routing_(params.friction_len) {
  update_force(angle_rad, 0.0);
  temperature_c_ = steady_temperature_c();  // the motor has been holding this tension for a while
}

double MuscleUnit::update_force(double angle_rad, double vel_rad_s) {
  path_length_m_ = geometry_.path_length_m(angle_rad);
  const double path_rate_m_s = geometry_.length_slope_m(angle_rad) * vel_rad_s;

  // Above its current limit the winch cannot hold: it back-drives, paying out wire until the
  // stretch carries exactly t_max.
  const double max_stretch_m = params_.t_max / params_.k_wire;
  if (path_length_m_ - free_length_m_ > max_stretch_m) free_length_m_ = path_length_m_ - max_stretch_m;

  // The wire slides through its sheath by roughly the mean motion of its two ends.
  const double slide_m = 0.5 * (path_length_m_ + free_length_m_);
  routing_.slide(slide_m - slide_ref_m_);
  slide_ref_m_ = slide_m;

  const double stretch_m = path_length_m_ - free_length_m_;
  double tension = 0;  // a wire only pulls: slack (δ ≤ 0) or a fast-relaxing wire carries nothing
  if (stretch_m > 0) {
    tension = params_.k_wire * stretch_m + params_.c_wire * (path_rate_m_s - free_length_rate_m_s_);
    tension = std::clamp(tension, 0.0, params_.t_max);
  }
  tension_n_ = tension;
  // Capstan friction: pulled out toward the joint (z → +1) the joint side carries more than the
  // winch; reeled in (z → −1) less. Either way it opposes the motion.
  joint_tension_n_ = tension * (1.0 + params_.friction_h * routing_.z());
  return -geometry_.length_slope_m(angle_rad) * joint_tension_n_;
}

void MuscleUnit::advance() {
  const double max_step_m = params_.winch_vmax * dt_;
  const double step_m = std::clamp(winch_alpha_ * (command_m_ - free_length_m_), -max_step_m, max_step_m);
  free_length_m_ += step_m;
  free_length_rate_m_s_ = step_m / dt_;
  temperature_c_ += thermal_alpha_ * (steady_temperature_c() - temperature_c_);
}

double MuscleUnit::steady_temperature_c() const {
  // Copper loss ∝ current² ∝ tension²; one thermal time constant. Deliberately simple: no
  // separate winding/housing nodes, no resistance-vs-temperature.
  const double load = tension_n_ / params_.t_max;
  return params_.motor_ambient_c + params_.motor_temp_rise_c * load * load;
}

// ---- Pedal --------------------------------------------------------------------------------

Pedal::Pedal(const PedalParams& params)
    : params_(params),
      contact_rad_(params.contact_deg * kDegToRad),
      pad_rad_(params.pad_deg * kDegToRad),
      travel_rad_(params.travel_deg * kDegToRad),
      friction_len_rad_(params.friction_len_deg * kDegToRad),
      friction_(params.friction_len_deg * kDegToRad) {}

double Pedal::update_torque(double angle_rad, double vel_rad_s) {
  if (released_) return 0.0;
  const double foot_rad = angle_rad - contact_rad_;  // how far the sole is past the pad
  const double stroke_rad = std::clamp(foot_rad - pad_rad_, 0.0, travel_rad_);
  friction_.slide(stroke_rad - stroke_rad_);
  stroke_rad_ = stroke_rad;
  if (foot_rad <= 0) return 0.0;

  double torque = params_.preload_nm * std::min(1.0, foot_rad / pad_rad_) +
                  params_.stiffness_nm_per_rad * stroke_rad_;
  // Friction acts only while the pedal is off its rest stop; faded in over one Dahl length so
  // the force is continuous when the pedal leaves the stop.
  torque += params_.friction_nm * friction_.z() * std::min(1.0, stroke_rad_ / friction_len_rad_);
  const double past_floor_rad = foot_rad - pad_rad_ - travel_rad_;
  if (past_floor_rad > 0) torque += params_.stop_stiffness * past_floor_rad + params_.stop_damping * vel_rad_s;
  return std::max(0.0, torque);  // the pad can push the sole, never pull it
}

void Pedal::set_released(bool released) {
  released_ = released;
  if (released) {
    stroke_rad_ = 0;
    friction_.reset();
  }
}

double Pedal::aps() const {
  const double fraction = stroke_fraction();
  if (fraction <= params_.aps_deadzone) return 0.0;
  return std::min(1.0, (fraction - params_.aps_deadzone) / (1.0 - params_.aps_deadzone));
}

// ---- Drivetrain ---------------------------------------------------------------------------

Drivetrain::Drivetrain(const ComsParams& params, double dt)
    : params_(params),
      dt_(dt),
      lag_alpha_(lag_factor(dt, params.lag)),
      delay_line_(static_cast<std::size_t>(std::lround(params.delay / dt)), 0.0) {}

double Drivetrain::map_torque_nm(double aps) const {
  if (aps <= params_.map_deadzone) return 0.0;
  const double x = std::min(1.0, (aps - params_.map_deadzone) / (1.0 - params_.map_deadzone));
  return params_.torque_limit * std::pow(x, params_.map_gamma);
}

void Drivetrain::step(double aps) {
  demand_nm_ = map_torque_nm(aps);
  double delayed_nm = demand_nm_;
  if (!delay_line_.empty()) {
    delayed_nm = delay_line_[delay_index_];
    delay_line_[delay_index_] = demand_nm_;
    delay_index_ = delay_index_ + 1 == delay_line_.size() ? 0 : delay_index_ + 1;
  }

  const double speed_kmh_now = speed_kmh();
  double command_nm = 0;
  if (delayed_nm > 0) {
    const double governor = std::clamp((params_.governor_kmh - speed_kmh_now) / params_.governor_band_kmh, 0.0, 1.0);
    command_nm = delayed_nm * governor;
  } else {
    command_nm = -params_.regen_torque * std::min(1.0, speed_kmh_now / params_.regen_fade_kmh);
  }
  ramped_nm_ = std::min(command_nm, ramped_nm_ + params_.torque_rate_up * dt_);  // tip-in; falls freely
  torque_nm_ += lag_alpha_ * (ramped_nm_ - torque_nm_);

  // The roller never turns backwards, so rolling friction always opposes positive speed: the
  // clamp at 0 is the exact stick condition (at rest, torque below the rolling resistance holds
  // the wheel still without chatter or creep).
  const double net_nm = torque_nm_ - params_.rolling_friction - params_.viscous * speed_rad_s_;
  speed_rad_s_ = std::max(0.0, speed_rad_s_ + dt_ * net_nm / params_.inertia);
}

// ---- WheelSpeedSensor ---------------------------------------------------------------------

WheelSpeedSensor::WheelSpeedSensor(const SensorParams& sensors, const SimParams& sim)
    : params_(sensors),
      window_kmh_(static_cast<std::size_t>(std::max(1L, std::lround(sensors.speed_avg_s / sim.dt))), 0.0),
      frame_period_steps_(static_cast<std::size_t>(std::max(1L, std::lround(1.0 / (sim.can_rate_hz * sim.dt))))),
      steps_to_frame_(frame_period_steps_) {}

bool WheelSpeedSensor::step(double true_speed_kmh, std::mt19937_64& rng) {
  window_kmh_[window_index_] = true_speed_kmh;
  window_index_ = window_index_ + 1 == window_kmh_.size() ? 0 : window_index_ + 1;
  if (--steps_to_frame_ > 0) return false;
  steps_to_frame_ = frame_period_steps_;

  // Summed afresh per frame (not a running sum) so no rounding drift accumulates over hours.
  const double mean_kmh =
      std::accumulate(window_kmh_.begin(), window_kmh_.end(), 0.0) / static_cast<double>(window_kmh_.size());
  const double measured_kmh = mean_kmh + params_.speed_noise_kmh * noise_(rng);
  const double quantized_kmh = std::round(measured_kmh / params_.speed_quant_kmh) * params_.speed_quant_kmh;
  reported_kmh_ = quantized_kmh < params_.speed_min_kmh ? 0.0 : quantized_kmh;
  ++frame_seq_;
  return true;
}

}  // namespace ddc::plant
