// Physics of the simulated ankle, pedal and COMS drivetrain against closed-form answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "ddc/plant/geometry.hpp"
#include "ddc/plant/plant.hpp"

namespace ddc::plant {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::uint64_t kSeed = 42;

PlantParams reference_params() { return load_plant_params(std::string(DDC_CONFIG_DIR) + "/plant.yaml"); }

PlantParams without_body_image_error(PlantParams p) {
  p.body_image_error.r_scale = {0, 0, 0};
  p.body_image_error.l_offset = {0, 0, 0};
  return p;
}

/// The adapter's command law on the nominal geometry: table(θ) − pretension.
std::array<double, kMuscleCount> command_for(const PlantParams& p, double angle_deg) {
  std::array<double, kMuscleCount> c{};
  for (int k = 0; k < kMuscleCount; ++k) {
    c[static_cast<std::size_t>(k)] = nominal_path_length_m(p, k, angle_deg) - p.muscles.pretension[static_cast<std::size_t>(k)];
  }
  return c;
}

bool same_sensors(const Sensors& a, const Sensors& b) {
  return a.wheel_speed_kmh == b.wheel_speed_kmh && a.speed_frame_seq == b.speed_frame_seq &&
         a.accel_pedal == b.accel_pedal && a.motor_torque_nm == b.motor_torque_nm &&
         a.joint_encoder_deg == b.joint_encoder_deg && a.muscle_length_m == b.muscle_length_m &&
         a.muscle_tension_n == b.muscle_tension_n && a.motor_temperature_c == b.motor_temperature_c;
}

void run_for(Plant& plant, double seconds) {
  const auto steps = static_cast<long>(std::lround(seconds / plant.params().sim.dt));
  for (long i = 0; i < steps; ++i) plant.step();
}

/// Moves the command linearly from `from_deg` to `to_deg` over `seconds`, calling `sample`
/// after each step with the command in force.
template <typename Sample>
void sweep(Plant& plant, double from_deg, double to_deg, double seconds, Sample&& sample) {
  const auto steps = static_cast<long>(std::lround(seconds / plant.params().sim.dt));
  for (long i = 1; i <= steps; ++i) {
    const double c = from_deg + (to_deg - from_deg) * static_cast<double>(i) / static_cast<double>(steps);
    plant.set_muscle_command(command_for(plant.params(), c));
    plant.step();
    sample(c);
  }
}

/// Steady wheel speed [km/h] the drive/loss balance gives at constant motor torque below the
/// governor: τ = rolling + viscous·ω.
double closed_form_speed_kmh(const PlantParams& p, double torque_nm) {
  const double omega = std::max(0.0, torque_nm - p.coms.rolling_friction) / p.coms.viscous;
  return omega * p.coms.wheel_radius * 3.6;
}

/// The map the ECU applies to a stroke fraction (APS dead zone, map dead zone, exponent).
double closed_form_torque_nm(const PlantParams& p, double stroke) {
  const double aps = stroke <= p.pedal.aps_deadzone ? 0 : (stroke - p.pedal.aps_deadzone) / (1 - p.pedal.aps_deadzone);
  if (aps <= p.coms.map_deadzone) return 0;
  return p.coms.torque_limit * std::pow((aps - p.coms.map_deadzone) / (1 - p.coms.map_deadzone), p.coms.map_gamma);
}

// ---- start state ----------------------------------------------------------------------------

TEST(PlantStart, FootRestsOnPedalInStaticEquilibrium) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  EXPECT_DOUBLE_EQ(plant.truth().ankle_deg, p.pedal.contact_deg);
  EXPECT_NEAR(plant.truth().muscle_torque_nm, 0.0, 1e-9);
  for (std::size_t k = 0; k < kMuscleCount; ++k) {
    const double tension = plant.truth().winch_tension_n[k];
    EXPECT_GT(tension, 50.0) << "wires start pretensioned";
    const double load = tension / p.muscles.t_max;  // motors start at their thermal steady state
    EXPECT_NEAR(plant.sensors().motor_temperature_c[k], p.muscles.motor_ambient_c + p.muscles.motor_temp_rise_c * load * load, 1e-9);
  }
  run_for(plant, 5.0);
  EXPECT_NEAR(plant.truth().ankle_deg, p.pedal.contact_deg, 1e-9) << "no start-up transient";
  EXPECT_EQ(plant.truth().speed_kmh, 0.0);
  EXPECT_EQ(plant.sensors().accel_pedal, 0.0);
}

TEST(PlantStart, NominalCommandAtContactIsTheStartCommandWithoutBodyImageError) {
  const PlantParams p = without_body_image_error(reference_params());
  Plant plant(p, kSeed);
  const auto nominal = command_for(p, p.pedal.contact_deg);
  for (std::size_t k = 0; k < nominal.size(); ++k) EXPECT_NEAR(plant.initial_command_m()[k], nominal[k], 1e-7);
}

// ---- muscles --------------------------------------------------------------------------------

TEST(PlantMuscle, SlackWireExertsNoForce) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  auto command = plant.initial_command_m();
  command[0] += 0.010;  // pay the tibialis anterior out 10 mm: far more than its stretch
  plant.set_muscle_command(command);
  run_for(plant, 2.0);
  EXPECT_LT(plant.truth().stretch_m[0], 0.0);
  EXPECT_EQ(plant.truth().joint_tension_n[0], 0.0);
  EXPECT_LT(std::abs(plant.sensors().muscle_tension_n[0]), 6 * p.sensors.tension_noise_n) << "load cell shows only noise";
  // Unopposed, the plantar flexors press the pedal until its spring balances them.
  EXPECT_GT(plant.truth().ankle_deg, p.pedal.contact_deg + 1.0);
}

TEST(PlantMuscle, HeldAngleIsATorqueBalanceOfWiresAndPedal) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 25.0));
  run_for(plant, 5.0);
  ASSERT_LT(std::abs(plant.truth().ankle_vel_dps), 1e-6);
  ASSERT_GT(plant.truth().pedal_stroke, 0.1) << "held on the pedal";
  // Muscle torque recomputed here from the true geometry and the tension arriving at the ankle.
  const double angle_rad = plant.truth().ankle_deg * kDegToRad;
  double muscle_nm = 0;
  for (int k = 0; k < kMuscleCount; ++k) {
    muscle_nm -= true_geometry(p, k).length_slope_m(angle_rad) * plant.truth().joint_tension_n[static_cast<std::size_t>(k)];
  }
  EXPECT_NEAR(muscle_nm, plant.truth().pedal_torque_nm, 1e-3);
  // And the pedal torque is its spring ± friction at this stroke.
  const double stroke_rad = plant.truth().pedal_stroke * p.pedal.travel_deg * kDegToRad;
  const double spring_nm = p.pedal.preload_nm + p.pedal.stiffness_nm_per_rad * stroke_rad;
  EXPECT_NEAR(plant.truth().pedal_torque_nm, spring_nm, p.pedal.friction_nm + 1e-9);
  EXPECT_GT(plant.truth().pedal_torque_nm, spring_nm + 0.9 * p.pedal.friction_nm) << "pressed: friction adds";
}

TEST(PlantMuscle, TensionSaturatesAtTheWinchLimit) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  auto command = plant.initial_command_m();
  command[1] -= 0.05;  // wind the soleus 50 mm: would be 2750 N on a rigid winch
  plant.set_muscle_command(command);
  double max_tension = 0;
  for (int i = 0; i < 3000; ++i) {
    plant.step();
    max_tension = std::max(max_tension, plant.truth().winch_tension_n[1]);
  }
  EXPECT_LE(max_tension, p.muscles.t_max + 1e-9);
  EXPECT_GT(max_tension, 0.95 * p.muscles.t_max);
}

// ---- hysteresis -------------------------------------------------------------------------------

TEST(PlantHysteresis, PedalPushesHarderWhilePressedThanWhileReleased) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  std::vector<double> stroke;
  std::vector<double> torque;
  auto record = [&](double) {
    stroke.push_back(plant.truth().pedal_stroke * p.pedal.travel_deg * kDegToRad);
    torque.push_back(plant.truth().pedal_torque_nm);
  };
  sweep(plant, p.pedal.contact_deg, 36.0, 20.0, record);
  sweep(plant, 36.0, p.pedal.contact_deg, 20.0, record);
  // ∮ τ dx over press-then-release = work lost to pedal friction > 0.
  double area = 0;
  for (std::size_t i = 1; i < stroke.size(); ++i) area += 0.5 * (torque[i] + torque[i - 1]) * (stroke[i] - stroke[i - 1]);
  const double range_rad = *std::max_element(stroke.begin(), stroke.end());
  ASSERT_GT(range_rad, 0.2);
  EXPECT_GT(area, 0.0);
  EXPECT_NEAR(area, 2 * p.pedal.friction_nm * range_rad, 0.2 * 2 * p.pedal.friction_nm * range_rad);
}

/// Lost motion on command reversal: after a slow rise to `peak_deg`, how far the command must
/// come back before the angle has dropped 0.05° from its peak.
double reversal_dead_band_deg(const PlantParams& p, double low_deg, double peak_deg) {
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, low_deg));
  run_for(plant, 2.0);
  sweep(plant, low_deg, peak_deg, 10.0, [](double) {});
  const double peak_angle = plant.truth().ankle_deg;
  double moved_at = low_deg;
  bool moved = false;
  sweep(plant, peak_deg, low_deg, 10.0, [&](double c) {
    if (!moved && plant.truth().ankle_deg < peak_angle - 0.05) {
      moved = true;
      moved_at = c;
    }
  });
  return peak_deg - moved_at;
}

TEST(PlantHysteresis, CommandReversalHasAFewDegreesOfDeadBand) {
  const PlantParams p = reference_params();
  const double off_pedal = reversal_dead_band_deg(p, -10.0, 8.0);
  const double on_pedal = reversal_dead_band_deg(p, 16.0, 34.0);
  RecordProperty("dead_band_off_pedal_deg", std::to_string(off_pedal));
  RecordProperty("dead_band_on_pedal_deg", std::to_string(on_pedal));
  EXPECT_GT(off_pedal, 1.0);
  EXPECT_LT(off_pedal, 3.0);
  EXPECT_GT(on_pedal, off_pedal + 0.5) << "pedal friction adds to the wire friction";
  EXPECT_GT(on_pedal, 1.5);
  EXPECT_LT(on_pedal, 4.0);
}

TEST(PlantHysteresis, WithoutFrictionThereIsNoDeadBand) {
  PlantParams p = reference_params();
  p.muscles.friction_h = 0;
  p.pedal.friction_nm = 0;
  p.ankle.coulomb = 0;
  EXPECT_LT(reversal_dead_band_deg(p, -10.0, 8.0), 0.3);
}

TEST(PlantHysteresis, AngleLagsTheCommandInBothDirections) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, -10.0));
  run_for(plant, 2.0);
  std::vector<double> command;
  std::vector<double> angle;
  auto record = [&](double c) {
    command.push_back(c);
    angle.push_back(plant.truth().ankle_deg);
  };
  sweep(plant, -10.0, 8.0, 10.0, record);
  const std::size_t mid_up = command.size() / 2;
  sweep(plant, 8.0, -10.0, 10.0, record);
  std::size_t mid_down = mid_up + 1;  // the falling-branch sample at the same command
  for (std::size_t i = mid_up + 1; i < command.size(); ++i) {
    if (std::abs(command[i] - command[mid_up]) < std::abs(command[mid_down] - command[mid_up])) mid_down = i;
  }
  ASSERT_GT(mid_down, command.size() / 2);
  ASSERT_NEAR(command[mid_up], command[mid_down], 1e-3);
  EXPECT_LT(angle[mid_up], command[mid_up]) << "rising: below the command";
  EXPECT_GT(angle[mid_down], angle[mid_up] + 1.5) << "falling: above the rising branch";
  double area = 0;  // ∮ θ dc: negative when the rising branch lies below the falling one
  for (std::size_t i = 1; i < command.size(); ++i) area += 0.5 * (angle[i] + angle[i - 1]) * (command[i] - command[i - 1]);
  EXPECT_LT(area, -10.0);
}

// ---- body image -------------------------------------------------------------------------------

double settled_error_deg(const PlantParams& p, double target_deg) {
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, target_deg));
  run_for(plant, 3.0);
  return plant.truth().ankle_deg - target_deg;
}

TEST(PlantBodyImage, CommandUnderPedalLoadIsMissedByDegrees) {
  const PlantParams p = reference_params();
  const double loaded_error = settled_error_deg(p, 30.0);
  const double loaded_error_exact_image = settled_error_deg(without_body_image_error(p), 30.0);
  const double unloaded_error_exact_image = settled_error_deg(without_body_image_error(p), 5.0);
  RecordProperty("loaded_error_deg", std::to_string(loaded_error));
  RecordProperty("loaded_error_exact_image_deg", std::to_string(loaded_error_exact_image));
  RecordProperty("unloaded_error_exact_image_deg", std::to_string(unloaded_error_exact_image));
  EXPECT_LT(loaded_error, -2.0) << "pedal load + body-image error leave the ankle short";
  EXPECT_LT(loaded_error, loaded_error_exact_image - 0.5) << "the body-image error itself is visible";
  EXPECT_LT(std::abs(unloaded_error_exact_image), 1.0) << "only routing friction remains";
}

// ---- drivetrain -------------------------------------------------------------------------------

TEST(PlantDrive, ConstantStrokeGivesTheClosedFormSteadySpeed) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 30.0));
  run_for(plant, 400.0);  // > 13 time constants
  const double stroke = plant.truth().pedal_stroke;
  const double torque = closed_form_torque_nm(p, stroke);
  ASSERT_GT(torque, p.coms.rolling_friction);
  EXPECT_NEAR(plant.truth().motor_torque_nm, torque, 1e-6);
  const double expected_kmh = closed_form_speed_kmh(p, torque);
  RecordProperty("steady_speed_kmh", std::to_string(plant.truth().speed_kmh));
  EXPECT_NEAR(plant.truth().speed_kmh, expected_kmh, 1e-3 * expected_kmh);
  EXPECT_NEAR(plant.sensors().wheel_speed_kmh, expected_kmh, 0.2) << "ECU speed tracks";
}

TEST(PlantDrive, SpeedTimeConstantAtFixedPedalIsTensOfSeconds) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 30.0));
  run_for(plant, 3.0);  // pedal pressed, torque through delay and ramp
  const double v_ss = closed_form_speed_kmh(p, plant.truth().motor_torque_nm);
  // Fit ln(1 − v/v_ss) = −t/τ + c by least squares from 5 s to 60 s.
  double st = 0, sy = 0, stt = 0, sty = 0;
  int n = 0;
  for (int s = 0; s < 60; ++s) {
    run_for(plant, 1.0);
    if (plant.time_s() < 5.0) continue;
    const double t = plant.time_s();
    const double y = std::log(1.0 - plant.truth().speed_kmh / v_ss);
    st += t, sy += y, stt += t * t, sty += t * y, ++n;
  }
  const double slope = (n * sty - st * sy) / (n * stt - st * st);
  const double tau_s = -1.0 / slope;
  RecordProperty("speed_time_constant_s", std::to_string(tau_s));
  EXPECT_GT(tau_s, 10.0);
  EXPECT_LT(tau_s, 60.0);
  EXPECT_NEAR(tau_s, p.coms.inertia / p.coms.viscous, 0.02 * p.coms.inertia / p.coms.viscous);
}

TEST(PlantDrive, GovernorCapsTopSpeedNearSixty) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 50.0));  // pedal on the floor
  double top_kmh = 0;
  for (int s = 0; s < 400; ++s) {
    run_for(plant, 1.0);
    top_kmh = std::max(top_kmh, plant.truth().speed_kmh);
  }
  ASSERT_EQ(plant.truth().pedal_stroke, 1.0);
  RecordProperty("top_speed_kmh", std::to_string(top_kmh));
  EXPECT_GT(top_kmh, p.coms.governor_kmh - p.coms.governor_band_kmh);
  EXPECT_LE(top_kmh, p.coms.governor_kmh);
  EXPECT_GT(closed_form_speed_kmh(p, p.coms.torque_limit), 2 * p.coms.governor_kmh) << "only the governor holds it";
}

TEST(PlantDrive, TipInRampLimitsRisingTorqueAfterTheDelay) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 50.0));
  double demand_at = -1;
  double first_torque_at = -1;
  double max_rate = 0;
  double previous = 0;
  for (int i = 0; i < 4000; ++i) {
    plant.step();
    if (demand_at < 0 && plant.truth().torque_demand_nm > 0) demand_at = plant.time_s();
    if (first_torque_at < 0 && plant.truth().motor_torque_nm > 0) first_torque_at = plant.time_s();
    max_rate = std::max(max_rate, (plant.truth().motor_torque_nm - previous) / p.sim.dt);
    previous = plant.truth().motor_torque_nm;
  }
  ASSERT_GT(demand_at, 0);
  EXPECT_NEAR(first_torque_at - demand_at, p.coms.delay, 2 * p.sim.dt);
  EXPECT_LE(max_rate, p.coms.torque_rate_up * (1 + 1e-9));
  EXPECT_GT(max_rate, 0.8 * p.coms.torque_rate_up) << "the ramp, not the lag, sets the rise";
  EXPECT_NEAR(plant.truth().motor_torque_nm, p.coms.torque_limit, 0.01);
}

TEST(PlantDrive, SpeedNeverGoesNegativeWithRegenAfterPedalOff) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 32.0));
  run_for(plant, 30.0);
  ASSERT_GT(plant.truth().speed_kmh, 10.0);
  plant.set_muscle_command(command_for(p, 0.0));  // foot off the pedal: regen, then rolling loss
  double min_kmh = 1e9;
  bool saw_regen = false;
  int zero_steps = 0;
  for (int i = 0; i < 200000; ++i) {
    plant.step();
    min_kmh = std::min(min_kmh, plant.truth().speed_kmh);
    saw_regen = saw_regen || plant.truth().motor_torque_nm < -0.9 * p.coms.regen_torque;
    zero_steps = plant.truth().speed_kmh == 0.0 ? zero_steps + 1 : 0;
  }
  EXPECT_TRUE(saw_regen);
  EXPECT_GE(min_kmh, 0.0);
  EXPECT_GT(zero_steps, 10000) << "comes to rest and stays exactly at 0 (no chatter)";
  EXPECT_EQ(plant.sensors().wheel_speed_kmh, 0.0);
}

TEST(PlantDrive, SpeedStaysExactlyZeroFromRestWithPedalOff) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 0.0));
  for (int i = 0; i < 10000; ++i) {
    plant.step();
    ASSERT_EQ(plant.truth().speed_kmh, 0.0) << "t = " << plant.time_s();
    ASSERT_EQ(plant.sensors().wheel_speed_kmh, 0.0);
    ASSERT_GE(plant.truth().motor_torque_nm, 0.0) << "no regen at standstill";
  }
}

TEST(PlantDrive, SmallTorqueAtRestDoesNotCreep) {
  PlantParams p = reference_params();
  p.coms.map_deadzone = 0;  // any stroke past the APS dead zone asks for torque
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 20.0));  // a few % of stroke
  run_for(plant, 10.0);
  ASSERT_GT(plant.truth().motor_torque_nm, 0.0);
  ASSERT_LT(plant.truth().motor_torque_nm, p.coms.rolling_friction);
  EXPECT_EQ(plant.truth().speed_kmh, 0.0);
}

// ---- e-stop -----------------------------------------------------------------------------------

TEST(PlantEstop, ReleasedPedalTransmitsNothingAndReengages) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 30.0));
  run_for(plant, 10.0);
  ASSERT_GT(plant.sensors().accel_pedal, 0.3);
  const double pressed_deg = plant.truth().ankle_deg;
  plant.set_pedal_estop(true);
  plant.step();
  EXPECT_EQ(plant.sensors().accel_pedal, 0.0);
  EXPECT_EQ(plant.truth().pedal_torque_nm, 0.0);
  EXPECT_TRUE(plant.truth().pedal_released);
  run_for(plant, 5.0);
  EXPECT_GT(plant.truth().ankle_deg, pressed_deg + 1.0) << "the foot follows the vanished load";
  EXPECT_LT(plant.truth().motor_torque_nm, 0.0) << "map at zero: regen";
  plant.set_pedal_estop(false);
  run_for(plant, 1.0);
  EXPECT_GT(plant.sensors().accel_pedal, 0.3);
}

// ---- sensors ----------------------------------------------------------------------------------

TEST(PlantSensors, ReportAtTheirRatesAndResolutions) {
  const PlantParams p = reference_params();
  Plant plant(p, kSeed);
  plant.set_muscle_command(command_for(p, 30.0));
  const double encoder_step = 360.0 / 4096.0;
  double previous_kmh = 0;
  int changes = 0;
  for (int i = 0; i < 20000; ++i) {
    plant.step();
    const Sensors& s = plant.sensors();
    EXPECT_NEAR(std::remainder(s.joint_encoder_deg, encoder_step), 0.0, 1e-9);
    EXPECT_NEAR(std::remainder(s.wheel_speed_kmh, p.sensors.speed_quant_kmh), 0.0, 1e-9);
    EXPECT_TRUE(s.wheel_speed_kmh == 0.0 || s.wheel_speed_kmh >= p.sensors.speed_min_kmh);
    if (s.wheel_speed_kmh != previous_kmh) ++changes;
    previous_kmh = s.wheel_speed_kmh;
  }
  EXPECT_EQ(plant.sensors().speed_frame_seq, static_cast<std::uint32_t>(20 * p.sim.can_rate_hz));
  EXPECT_LE(changes, static_cast<int>(20 * p.sim.can_rate_hz)) << "speed only changes on a frame";
  EXPECT_NEAR(plant.sensors().joint_encoder_deg, plant.truth().ankle_deg, encoder_step / 2 + 5 * p.sensors.encoder_noise_deg);
  EXPECT_NEAR(plant.sensors().wheel_speed_kmh, plant.truth().speed_kmh, 0.5) << "0.6 s average lags a little";
  for (std::size_t k = 0; k < kMuscleCount; ++k) {
    EXPECT_GT(plant.sensors().motor_temperature_c[k], p.muscles.motor_ambient_c);
    EXPECT_LT(plant.sensors().motor_temperature_c[k], p.muscles.motor_ambient_c + p.muscles.motor_temp_rise_c);
  }
}

TEST(PlantSensors, SameSeedSameTrajectoryBitForBit) {
  const PlantParams p = reference_params();
  Plant a(p, kSeed);
  Plant b(p, kSeed);
  Plant c(p, kSeed + 1);
  bool differs_with_other_seed = false;
  for (int i = 0; i < 30000; ++i) {
    const double cmd = 20.0 + 15.0 * std::sin(0.002 * i);
    a.set_muscle_command(command_for(p, cmd));
    b.set_muscle_command(command_for(p, cmd));
    c.set_muscle_command(command_for(p, cmd));
    a.step();
    b.step();
    c.step();
    ASSERT_TRUE(same_sensors(a.sensors(), b.sensors())) << "step " << i;
    ASSERT_EQ(a.truth().ankle_deg, b.truth().ankle_deg);
    ASSERT_EQ(a.truth().speed_kmh, b.truth().speed_kmh);
    differs_with_other_seed = differs_with_other_seed || a.sensors().joint_encoder_deg != c.sensors().joint_encoder_deg;
  }
  EXPECT_TRUE(differs_with_other_seed) << "the seed drives the noise";
  EXPECT_EQ(a.truth().ankle_deg, c.truth().ankle_deg) << "noise is in the sensors, not the physics";
}

}  // namespace
}  // namespace ddc::plant
