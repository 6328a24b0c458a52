// The plant's elements in isolation: Dahl friction, pedal sensor, accelerator map.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "ddc/plant/elements.hpp"

namespace ddc::plant {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

PlantParams reference_params() { return load_plant_params(std::string(DDC_CONFIG_DIR) + "/plant.yaml"); }

TEST(DahlFriction, ReversesOverAFewLengthsWhateverTheStepSize) {
  constexpr double kLength = 0.5e-3;
  for (const double step : {1e-6, 2e-5}) {  // sliding per call: the rate is irrelevant, only distance
    DahlFriction f(kLength);
    for (double s = 0; s < 10 * kLength; s += step) f.slide(step);
    EXPECT_GT(f.z(), 0.999);
    for (double s = 0; s < 3 * kLength; s += step) f.slide(-step);
    // Exact solution of dz/ds = (−1 − z)/L from z = 1 over 3 L: −1 + 2 e^−3.
    EXPECT_NEAR(f.z(), -1 + 2 * std::exp(-3.0), 0.01) << "step " << step;
  }
}

TEST(DahlFriction, StaysBoundedForHugeSteps) {
  DahlFriction f(1e-3);
  f.slide(1.0);
  EXPECT_LE(f.z(), 1.0);
  f.slide(-5.0);
  EXPECT_GE(f.z(), -1.0);
}

TEST(PedalElement, ApsIsZeroInsideItsDeadZoneThenLinear) {
  const PlantParams p = reference_params();
  Pedal pedal(p.pedal);
  const double start_rad = (p.pedal.contact_deg + p.pedal.pad_deg) * kDegToRad;
  const double travel_rad = p.pedal.travel_deg * kDegToRad;
  pedal.update_torque(start_rad + 0.02 * travel_rad, 0);
  EXPECT_NEAR(pedal.stroke_fraction(), 0.02, 1e-12);
  EXPECT_EQ(pedal.aps(), 0.0);
  pedal.update_torque(start_rad + 0.5 * travel_rad, 0);
  EXPECT_NEAR(pedal.aps(), (0.5 - p.pedal.aps_deadzone) / (1 - p.pedal.aps_deadzone), 1e-12);
  pedal.update_torque(start_rad + 2.0 * travel_rad, 0);
  EXPECT_EQ(pedal.aps(), 1.0);
}

TEST(PedalElement, ContactForceRisesThroughThePadToThePreload) {
  const PlantParams p = reference_params();
  Pedal pedal(p.pedal);
  const double contact_rad = p.pedal.contact_deg * kDegToRad;
  EXPECT_EQ(pedal.update_torque(contact_rad - 0.01, 0), 0.0) << "foot off the pad";
  EXPECT_NEAR(pedal.update_torque(contact_rad + 0.5 * p.pedal.pad_deg * kDegToRad, 0), 0.5 * p.pedal.preload_nm, 1e-12);
  EXPECT_EQ(pedal.stroke_fraction(), 0.0) << "the pedal has not left its rest stop";
  pedal.set_released(true);
  EXPECT_EQ(pedal.update_torque(contact_rad + 0.3, 0), 0.0);
  EXPECT_EQ(pedal.aps(), 0.0);
}

TEST(DrivetrainElement, MapHasDeadZoneAndProgressiveExponent) {
  const PlantParams p = reference_params();
  const Drivetrain d(p.coms, p.sim.dt);
  EXPECT_EQ(d.map_torque_nm(p.coms.map_deadzone), 0.0);
  EXPECT_EQ(d.map_torque_nm(1.0), p.coms.torque_limit);
  const double half = p.coms.map_deadzone + 0.5 * (1 - p.coms.map_deadzone);
  EXPECT_NEAR(d.map_torque_nm(half), p.coms.torque_limit * std::pow(0.5, p.coms.map_gamma), 1e-12);
  EXPECT_LT(d.map_torque_nm(half), 0.5 * p.coms.torque_limit) << "progressive";
}

}  // namespace
}  // namespace ddc::plant
