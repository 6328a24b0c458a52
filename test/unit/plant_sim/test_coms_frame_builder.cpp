// ComsFrameBuilder: plant readings → COMS frames that decode back to the same physical values
// with valid rolling counters and checksums, through the same DbcCodec + checks and the same
// VehicleStateTracker vehicle_can_adapter uses.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "ddc/plant/params.hpp"
#include "ddc/plant/plant.hpp"
#include "ddc/plant_sim/coms_frame_builder.hpp"
#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

namespace ddc::plant_sim {
namespace {

using namespace std::chrono_literals;

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }
can::DbcDatabase coms_dbc() { return can::load_dbc(config("coms.dbc")); }
std::vector<can::CheckConfig> coms_checks() { return can::load_check_config(config("coms_checks.yaml")); }
ComsFrameBuilder make_builder(ComsSignalNames names = {}) { return ComsFrameBuilder(coms_dbc(), coms_checks(), names); }
/// The receiver's decoder: its own codec with the same checks.
can::DbcCodec receiver() { return can::DbcCodec(coms_dbc(), coms_checks()); }

/// A reading that varies per cycle k, on the signals' resolution.
ComsReading reading(int k) {
  return {.speed_kmh = 0.01 * (k * 137 % 5000), .accel_pedal = 0.001 * (k * 37 % 1000),
          .motor_torque_nm = 0.01 * (k * 53 % 1000) - 2.0, .torque_demand_nm = 0.01 * (k * 29 % 500)};
}

TEST(ComsFrameBuilder, SendsPedalAndTorqueBeforeSpeed) {
  ComsFrameBuilder b = make_builder();
  EXPECT_EQ(b.message_names(), (std::vector<std::string>{"COMS_ACCEL_PEDAL", "COMS_MOTOR", "COMS_WHEEL_SPEED"}));
  const auto& frames = b.build(reading(1), 20ms);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].id, 417u);
  EXPECT_EQ(frames[1].id, 418u);
  EXPECT_EQ(frames[2].id, 416u);
  for (const auto& f : frames) EXPECT_EQ(f.timestamp, 20ms) << "frames carry the sim-time stamp";
}

TEST(ComsFrameBuilder, FramesDecodeToTheSameValuesWithValidChecksAcrossCounterRollover) {
  ComsFrameBuilder b = make_builder();
  can::DbcCodec rx = receiver();
  constexpr int kCycles = 40;  // the 4-bit counters roll over twice
  for (int k = 0; k < kCycles; ++k) {
    SCOPED_TRACE("cycle " + std::to_string(k));
    const ComsReading r = reading(k);
    for (const can::CanFrame& f : b.build(r, k * 20ms)) {
      const can::DecodedFrame d = rx.decode(f);
      ASSERT_EQ(d.status, can::DecodeStatus::kOk) << can::to_string(d.status) << " in " << d.message->name;
      if (d.message->name == "COMS_WHEEL_SPEED") {
        EXPECT_NEAR(*d.get("WHEEL_SPEED"), r.speed_kmh, 1e-9);
        EXPECT_EQ(*d.get("WHEEL_SPEED_STATUS"), r.speed_kmh > 0 ? kSpeedStatusValid : kSpeedStatusBelowMinSpeed);
        EXPECT_EQ(*d.get("WHEEL_SPEED_COUNTER"), k % 16);
      } else if (d.message->name == "COMS_ACCEL_PEDAL") {
        EXPECT_NEAR(*d.get("ACCEL_PEDAL_POSITION") * 0.01, r.accel_pedal, 1e-9);
        EXPECT_EQ(*d.get("ACCEL_PEDAL_IDLE"), r.accel_pedal > 0 ? 0.0 : 1.0);
        EXPECT_EQ(*d.get("ACCEL_PEDAL_COUNTER"), k % 16);
      } else {
        EXPECT_NEAR(*d.get("MOTOR_TORQUE"), r.motor_torque_nm, 1e-9);
        EXPECT_NEAR(*d.get("MOTOR_TORQUE_DEMAND"), r.torque_demand_nm, 1e-9);
        EXPECT_EQ(*d.get("MOTOR_COUNTER"), k % 16);
      }
    }
  }
}

TEST(ComsFrameBuilder, ClampsValuesToTheSignalRanges) {
  ComsFrameBuilder b = make_builder();
  can::DbcCodec rx = receiver();
  const auto& frames = b.build({.speed_kmh = -3.0, .accel_pedal = 1.7, .motor_torque_nm = 500.0, .torque_demand_nm = 0},
                               0ns);
  EXPECT_EQ(*rx.decode(frames[0]).get("ACCEL_PEDAL_POSITION"), 100.0);
  EXPECT_NEAR(*rx.decode(frames[1]).get("MOTOR_TORQUE"), 327.67, 1e-9);
  EXPECT_EQ(*rx.decode(frames[2]).get("WHEEL_SPEED"), 0.0);
}

TEST(ComsFrameBuilder, ResetRestartsTheRollingCounters) {
  ComsFrameBuilder b = make_builder();
  for (int k = 0; k < 5; ++k) b.build(reading(k), 0ns);
  b.reset();
  can::DbcCodec rx = receiver();
  EXPECT_EQ(*rx.decode(b.build(reading(0), 0ns)[2]).get("WHEEL_SPEED_COUNTER"), 0.0);
}

TEST(ComsFrameBuilder, APlantRunDecodesInTheAdaptersTrackerWithoutAnError) {
  const plant::PlantParams params = plant::load_plant_params(config("plant.yaml"));
  plant::Plant p(params, 7);
  // Press: soleus and gastrocnemius 15 mm shorter, tibialis anterior 12 mm longer.
  plant::PerMuscle press = p.initial_command_m();
  press[0] += 0.012;
  press[1] -= 0.015;
  press[2] -= 0.015;
  p.set_muscle_command(press);

  ComsFrameBuilder b = make_builder();
  vehicle_can_adapter::TrackerOptions o;
  o.use_frame_timestamps = true;
  vehicle_can_adapter::VehicleStateTracker tracker(can::DbcCodec(coms_dbc(), coms_checks()), o);
  tracker.start(0ns);
  std::uint32_t seq = p.sensors().speed_frame_seq;
  std::uint64_t cycles = 0;
  std::optional<vehicle_can_adapter::VehicleStateSample> last;
  constexpr int kSteps = 8000;  // 8 s
  for (int i = 1; i <= kSteps; ++i) {
    p.step();
    const std::chrono::nanoseconds t = i * 1ms;
    while (seq != p.sensors().speed_frame_seq) {
      ++seq;
      ++cycles;
      const plant::Sensors& s = p.sensors();
      for (const can::CanFrame& f : b.build({s.wheel_speed_kmh, s.accel_pedal, s.motor_torque_nm, p.truth().torque_demand_nm}, t)) {
        if (auto sample = tracker.on_frame(f, t)) {
          last = sample;
          EXPECT_NEAR(sample->speed_kmh, s.wheel_speed_kmh, 1e-9);
          EXPECT_NEAR(sample->accel_pedal, s.accel_pedal, 0.0005 + 1e-9) << "0.1 % resolution";
          EXPECT_NEAR(sample->motor_torque_nm, s.motor_torque_nm, 0.005 + 1e-9) << "0.01 Nm resolution";
        }
      }
    }
  }
  EXPECT_EQ(cycles, 400u) << "50 Hz for 8 s";
  const vehicle_can_adapter::FrameCounters& c = tracker.counters();
  EXPECT_EQ(c.speed_frames, cycles);
  EXPECT_EQ(c.used, 3 * cycles);
  EXPECT_EQ(c.checksum_errors, 0u);
  EXPECT_EQ(c.counter_errors, 0u);
  EXPECT_EQ(c.counter_jumps, 0u);
  EXPECT_EQ(c.length_errors, 0u);
  ASSERT_TRUE(last.has_value());
  EXPECT_GT(last->speed_kmh, 0.0) << "pressing the pedal for 8 s moves the car";
}

TEST(ComsFrameBuilder, RejectsSignalsTheDatabaseCannotCarryNamingTheSetting) {
  const auto reason = [](ComsSignalNames names) -> std::string {
    try {
      make_builder(std::move(names));
    } catch (const FrameBuilderConfigError& e) {
      return e.what();
    }
    return "accepted";
  };
  ComsSignalNames unknown;
  unknown.speed = "SPEED";
  EXPECT_NE(reason(unknown).find("speed_signal = 'SPEED': no message in"), std::string::npos) << reason(unknown);
  ComsSignalNames missing;
  missing.motor_torque = "";
  EXPECT_NE(reason(missing).find("motor_torque_signal = ''"), std::string::npos) << reason(missing);
  ComsSignalNames unfed;
  unfed.motor_torque_demand = "";  // COMS_MOTOR would be sent without a value for it
  EXPECT_NE(reason(unfed).find("signal MOTOR_TORQUE_DEMAND has no source"), std::string::npos) << reason(unfed);
  ComsSignalNames twice;
  twice.motor_torque_demand = "MOTOR_TORQUE";
  EXPECT_NE(reason(twice).find("already used"), std::string::npos) << reason(twice);
  ComsSignalNames scale;
  scale.accel_pedal_scale = 0;
  EXPECT_NE(reason(scale).find("accel_pedal_scale"), std::string::npos) << reason(scale);
}

TEST(ComsFrameBuilder, WithoutChecksTheCounterSignalsHaveNoSource) {
  try {
    ComsFrameBuilder(coms_dbc(), {}, ComsSignalNames{});
    ADD_FAILURE() << "frames without counters were accepted";
  } catch (const FrameBuilderConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("_COUNTER has no source"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ddc::plant_sim
