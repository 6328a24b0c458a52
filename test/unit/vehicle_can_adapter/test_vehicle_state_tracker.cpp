// VehicleStateTracker in simulated time: checks, the filtered acceleration, staleness.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

namespace ddc::vehicle_can_adapter {
namespace {

using namespace std::chrono_literals;

constexpr Nanos kFramePeriod = 20ms;  // COMS frames at 50 Hz
constexpr Nanos kStaleTimeout = 100ms;
constexpr double kRampAccelMps2 = 5.0;
// 5 m/s² over 20 ms = 0.36 km/h per frame: a whole number of the signal's 0.01 km/h steps.
constexpr double kRampStepKmh = kRampAccelMps2 * 3.6 * 0.02;

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

can::DbcCodec coms_codec() {
  return can::DbcCodec(can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml")));
}

TrackerOptions options(double tau_s = 0.0) {
  TrackerOptions o;
  o.stale_timeout = kStaleTimeout;
  o.accel_filter_tau_s = tau_s;
  return o;
}

/// Plays the ECU: encodes COMS frames with rolling counters and checksums.
class Ecu {
 public:
  can::CanFrame speed(double kmh, Nanos t) {
    can::CanFrame f = codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", kmh}, {"WHEEL_SPEED_STATUS", 0}});
    f.timestamp = t;
    return f;
  }
  can::CanFrame pedal(double percent) {
    return codec_.encode("COMS_ACCEL_PEDAL", {{"ACCEL_PEDAL_POSITION", percent}, {"ACCEL_PEDAL_IDLE", 0}});
  }
  can::CanFrame torque(double nm) {
    return codec_.encode("COMS_MOTOR", {{"MOTOR_TORQUE", nm}, {"MOTOR_TORQUE_DEMAND", nm}});
  }

 private:
  can::DbcCodec codec_ = coms_codec();
};

Nanos frame_time(int k) { return k * kFramePeriod; }

TEST(VehicleStateTracker, AccelerationFollowsTheFirstOrderFilterOnARamp) {
  // tau = 60 ms and 20 ms steps: alpha = 0.02 / (0.06 + 0.02) = 0.25, so after k ramp frames
  // the estimate is a · (1 − 0.75^k).
  VehicleStateTracker tracker(coms_codec(), options(0.06));
  Ecu ecu;
  tracker.start(0ns);
  constexpr int kRestFrames = 3;
  for (int k = 0; k < kRestFrames; ++k) {
    const auto s = tracker.on_frame(ecu.speed(10.0, frame_time(k)), frame_time(k));
    ASSERT_TRUE(s);
    EXPECT_DOUBLE_EQ(s->accel_mps2, 0.0);
  }
  for (int k = 1; k <= 30; ++k) {
    const Nanos t = frame_time(kRestFrames - 1 + k);
    const auto s = tracker.on_frame(ecu.speed(10.0 + k * kRampStepKmh, t), t);
    ASSERT_TRUE(s);
    EXPECT_NEAR(s->accel_mps2, kRampAccelMps2 * (1.0 - std::pow(0.75, k)), 1e-6) << "ramp frame " << k;
    EXPECT_NEAR(s->speed_kmh, 10.0 + k * kRampStepKmh, 1e-9);
    EXPECT_TRUE(s->valid);
  }
}

TEST(VehicleStateTracker, UnfilteredAccelerationIsTheDifferenceQuotient) {
  VehicleStateTracker tracker(coms_codec(), options(0.0));
  Ecu ecu;
  tracker.start(0ns);
  EXPECT_DOUBLE_EQ(tracker.on_frame(ecu.speed(20.0, frame_time(0)), frame_time(0))->accel_mps2, 0.0);
  for (int k = 1; k < 5; ++k) {
    const auto s = tracker.on_frame(ecu.speed(20.0 + k * kRampStepKmh, frame_time(k)), frame_time(k));
    EXPECT_NEAR(s->accel_mps2, kRampAccelMps2, 1e-6);
  }
}

TEST(VehicleStateTracker, DifferentiatesOverFrameTimestampsNotArrivalJitter) {
  VehicleStateTracker tracker(coms_codec(), options(0.0));
  Ecu ecu;
  tracker.start(0ns);
  const Nanos jitter[] = {0ms, 7ms, 1ms, 9ms, 3ms};
  for (int k = 0; k < 5; ++k) {
    const auto s = tracker.on_frame(ecu.speed(5.0 + k * kRampStepKmh, frame_time(k)), frame_time(k) + jitter[k]);
    if (k > 0) {
      EXPECT_NEAR(s->accel_mps2, kRampAccelMps2, 1e-6) << "frame " << k;
    }
    EXPECT_EQ(s->stamp, frame_time(k) + jitter[k]) << "the stamp is the arrival time";
  }
}

TEST(VehicleStateTracker, DifferentiatesOverArrivalTimesWhenToldTo) {
  TrackerOptions o = options(0.0);
  o.use_frame_timestamps = false;  // sim time: the kernel's stamps are on another clock
  VehicleStateTracker tracker(coms_codec(), o);
  Ecu ecu;
  tracker.start(0ns);
  tracker.on_frame(ecu.speed(5.0, 123456789ns), 0ms);
  const auto s = tracker.on_frame(ecu.speed(5.0 + kRampStepKmh, 1ns), 40ms);
  EXPECT_NEAR(s->accel_mps2, kRampAccelMps2 / 2, 1e-6);
}

TEST(VehicleStateTracker, DropsAndCountsABadChecksum) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  ASSERT_TRUE(tracker.on_frame(ecu.speed(10.0, frame_time(0)), frame_time(0)));
  can::CanFrame bad = ecu.speed(99.0, frame_time(1));
  bad.data[3] ^= 0x01;  // WHEEL_SPEED_CHECKSUM is byte 3
  EXPECT_FALSE(tracker.on_frame(bad, frame_time(1)));
  EXPECT_EQ(tracker.counters().checksum_errors, 1u);
  EXPECT_EQ(tracker.counters().dropped(), 1u);

  // The next good frame is used; its counter is two ahead of the last good one.
  const auto s = tracker.on_frame(ecu.speed(10.5, frame_time(2)), frame_time(2));
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->speed_kmh, 10.5, 1e-9);
  EXPECT_EQ(tracker.counters().counter_jumps, 1u);
  EXPECT_EQ(tracker.counters().frames_lost, 1u);
  EXPECT_EQ(tracker.counters().speed_frames, 2u);
}

TEST(VehicleStateTracker, DropsAndCountsARepeatedCounter) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  const can::CanFrame f = ecu.speed(12.0, frame_time(0));
  ASSERT_TRUE(tracker.on_frame(f, frame_time(0)));
  EXPECT_FALSE(tracker.on_frame(f, frame_time(1))) << "a stuck transmitter repeats its counter";
  EXPECT_EQ(tracker.counters().counter_errors, 1u);
  EXPECT_EQ(tracker.counters().speed_frames, 1u);
}

TEST(VehicleStateTracker, DropsAndCountsAWrongLength) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  can::CanFrame f = ecu.speed(12.0, frame_time(0));
  f.length = 5;  // COMS_WHEEL_SPEED is 4 bytes
  EXPECT_FALSE(tracker.on_frame(f, frame_time(0)));
  EXPECT_EQ(tracker.counters().length_errors, 1u);
  EXPECT_EQ(tracker.counters().dropped(), 1u);
}

TEST(VehicleStateTracker, IgnoresFramesOfOtherMessages) {
  VehicleStateTracker tracker(coms_codec(), options());
  tracker.start(0ns);
  const std::uint8_t payload[] = {1, 2, 3};
  EXPECT_FALSE(tracker.on_frame(can::CanFrame::make(0x123, payload), 0ns));
  EXPECT_EQ(tracker.counters().ignored, 1u);
  EXPECT_EQ(tracker.counters().dropped(), 0u);
}

TEST(VehicleStateTracker, CarriesScaledPedalAndTorqueIntoTheSpeedSample) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  EXPECT_FALSE(tracker.on_frame(ecu.pedal(42.5), 1ms)) << "only speed frames make a sample";
  EXPECT_FALSE(tracker.on_frame(ecu.torque(-1.25), 2ms));
  const auto s = tracker.on_frame(ecu.speed(7.0, 3ms), 3ms);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->accel_pedal, 0.425, 1e-12);
  EXPECT_NEAR(s->motor_torque_nm, -1.25, 1e-12);
  EXPECT_NEAR(s->speed_kmh, 7.0, 1e-12);
}

TEST(VehicleStateTracker, GoesStaleAfterTheTimeoutAndRecoversByItself) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  for (int k = 0; k < 3; ++k) tracker.on_frame(ecu.speed(10.0 + k * kRampStepKmh, frame_time(k)), frame_time(k));
  const Nanos last = frame_time(2);

  EXPECT_FALSE(tracker.on_tick(last + kStaleTimeout)) << "exactly at the timeout is still fresh";
  EXPECT_FALSE(tracker.stale());
  const auto stale = tracker.on_tick(last + kStaleTimeout + 1ns);
  ASSERT_TRUE(stale);
  EXPECT_FALSE(stale->valid);
  EXPECT_EQ(stale->age, kStaleTimeout + 1ns);
  EXPECT_NEAR(stale->speed_kmh, 10.0 + 2 * kRampStepKmh, 1e-9) << "the last known speed";
  EXPECT_EQ(tracker.assess(last + kStaleTimeout + 1ns).level, TrackerHealth::Level::kError);
  EXPECT_EQ(tracker.counters().stale_events, 1u);
  const auto later = tracker.on_tick(last + 500ms);
  ASSERT_TRUE(later);
  EXPECT_EQ(later->age, 500ms);

  const Nanos resume = 1s;
  const auto back = tracker.on_frame(ecu.speed(30.0, resume), resume);
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->valid);
  EXPECT_EQ(back->age, 0ns);
  EXPECT_DOUBLE_EQ(back->accel_mps2, 0.0) << "no derivative across the gap";
  EXPECT_FALSE(tracker.on_tick(resume + kFramePeriod));
  EXPECT_NE(tracker.assess(resume).level, TrackerHealth::Level::kError);
  EXPECT_EQ(tracker.counters().stale_events, 1u);
}

TEST(VehicleStateTracker, IsStaleWhenNoSpeedFrameArrivesAfterStart) {
  VehicleStateTracker tracker(coms_codec(), options());
  tracker.start(5s);
  EXPECT_FALSE(tracker.on_tick(5s + kStaleTimeout));
  const auto s = tracker.on_tick(5s + kStaleTimeout + 1ms);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->valid);
  EXPECT_EQ(s->age, kStaleTimeout + 1ms);
  EXPECT_NE(tracker.assess(5s + kStaleTimeout + 1ms).message.find("since start"), std::string::npos);
}

TEST(VehicleStateTracker, WarnsOnceForFramesDroppedSinceTheLastAssessment) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  tracker.on_frame(ecu.pedal(0), 0ns);
  tracker.on_frame(ecu.torque(0), 0ns);
  can::CanFrame f = ecu.speed(1.0, 0ns);
  tracker.on_frame(f, 0ns);
  tracker.on_frame(f, 1ms);  // repeated counter
  const TrackerHealth first = tracker.assess(2ms);
  EXPECT_EQ(first.level, TrackerHealth::Level::kWarn);
  EXPECT_NE(first.message.find("1 frame(s) dropped"), std::string::npos) << first.message;
  EXPECT_EQ(tracker.assess(3ms).level, TrackerHealth::Level::kOk);
}

TEST(VehicleStateTracker, WarnsWhenThePedalIsStale) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  tracker.on_frame(ecu.torque(0), 0ns);
  tracker.on_frame(ecu.speed(1.0, 0ns), 0ns);
  const TrackerHealth h = tracker.assess(kStaleTimeout + 1ns);
  EXPECT_EQ(h.level, TrackerHealth::Level::kWarn);
  EXPECT_NE(h.message.find("ACCEL_PEDAL_POSITION stale"), std::string::npos) << h.message;
}

TEST(VehicleStateTracker, StartForgetsCountersAndState) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  tracker.on_frame(ecu.speed(50.0, 0ns), 0ns);
  tracker.start(1s);
  EXPECT_EQ(tracker.counters().received, 0u);
  EXPECT_FALSE(tracker.sample(1s).valid);
  EXPECT_DOUBLE_EQ(tracker.sample(1s).speed_kmh, 0.0);
}

TEST(VehicleStateTracker, DropsSpeedsAboveTheMaximumAndGoesStaleWhileTheyLast) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  ASSERT_TRUE(tracker.on_frame(ecu.speed(50.0, frame_time(0)), frame_time(0)));
  // 90 km/h is above the 70 km/h default (the COMS governor is 60): never published, counted.
  for (int k = 1; k <= 10; ++k) {
    EXPECT_FALSE(tracker.on_frame(ecu.speed(90.0, frame_time(k)), frame_time(k))) << "frame " << k;
  }
  EXPECT_EQ(tracker.counters().implausible_speeds, 10u);
  EXPECT_EQ(tracker.counters().dropped(), 10u);
  const auto stale = tracker.on_tick(frame_time(10));
  ASSERT_TRUE(stale) << "persisting implausible speeds make the state stale";
  EXPECT_FALSE(stale->valid);
  EXPECT_DOUBLE_EQ(stale->speed_kmh, 50.0);
  EXPECT_NE(tracker.assess(frame_time(10)).message.find("no valid WHEEL_SPEED"), std::string::npos);
}

TEST(VehicleStateTracker, DropsAJumpNoCarCanMakeInOneFrame) {
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  ASSERT_TRUE(tracker.on_frame(ecu.speed(10.0, frame_time(0)), frame_time(0)));
  // +20 km/h in 20 ms is 278 m/s²: dropped; the frames around it go on.
  EXPECT_FALSE(tracker.on_frame(ecu.speed(30.0, frame_time(1)), frame_time(1)));
  const auto next = tracker.on_frame(ecu.speed(10.2, frame_time(2)), frame_time(2));
  ASSERT_TRUE(next);
  EXPECT_DOUBLE_EQ(next->speed_kmh, 10.2);
  EXPECT_TRUE(next->valid);
  EXPECT_EQ(tracker.counters().implausible_speeds, 1u);
  // A real (if hard) change passes: 5 m/s² ramp frames, as in the tests above.
  for (int k = 3; k < 10; ++k) {
    EXPECT_TRUE(tracker.on_frame(ecu.speed(10.2 + (k - 2) * kRampStepKmh, frame_time(k)), frame_time(k)));
  }
  // After a gap the car may have moved further: 10 m/s² for 1 s is 36 km/h.
  EXPECT_TRUE(tracker.on_frame(ecu.speed(40.0, frame_time(9) + 1s), frame_time(9) + 1s));
}

TEST(VehicleStateTracker, TheJumpCheckAllowsOneSendPeriodPerFrameTheCounterSaysWasSent) {
  // 9 frames lost, and the next arrives 1 ms of node time after the last accepted one (a
  // backlog read at once, or a sim clock that lagged): a 5 m/s² ramp moved 3.6 km/h over the
  // 10 frame periods. By arrival time that is a jump (1.04 km/h allowed); by the counter it is
  // 10 × 20 ms (the DBC's GenMsgCycleTime) at up to 10 m/s², 8.2 km/h.
  VehicleStateTracker tracker(coms_codec(), options());
  EXPECT_EQ(tracker.speed_frame_period(), 20ms) << "GenMsgCycleTime of COMS_WHEEL_SPEED";
  Ecu ecu;
  tracker.start(0ns);
  ASSERT_TRUE(tracker.on_frame(ecu.speed(10.0, frame_time(0)), frame_time(0)));
  for (int k = 1; k <= 9; ++k) ecu.speed(10.0 + k * kRampStepKmh, frame_time(k));  // lost on the way
  const auto after_loss = tracker.on_frame(ecu.speed(10.0 + 10 * kRampStepKmh, frame_time(10)), 1ms);
  ASSERT_TRUE(after_loss) << "a real change across lost frames taken for a jump";
  EXPECT_EQ(tracker.counters().frames_lost, 9u);
  EXPECT_EQ(tracker.counters().implausible_speeds, 0u);
  // A spike in the very next frame is still one frame's change: dropped.
  EXPECT_FALSE(tracker.on_frame(ecu.speed(50.0, frame_time(11)), 2ms));
  EXPECT_EQ(tracker.counters().implausible_speeds, 1u);

  // With the allowance off (0), only the arrival times count: the same loss is a jump.
  TrackerOptions by_arrival = options();
  by_arrival.speed_frame_period = 0ns;
  VehicleStateTracker strict(coms_codec(), by_arrival);
  Ecu ecu2;
  strict.start(0ns);
  ASSERT_TRUE(strict.on_frame(ecu2.speed(10.0, frame_time(0)), frame_time(0)));
  for (int k = 1; k <= 9; ++k) ecu2.speed(10.0 + k * kRampStepKmh, frame_time(k));
  EXPECT_FALSE(strict.on_frame(ecu2.speed(10.0 + 10 * kRampStepKmh, frame_time(10)), 1ms));
}

TEST(VehicleStateTracker, RecoversFromALossTheCounterHidesWhileTheArrivalClockStandsStill) {
  // 16 frames lost: the 4-bit counter wraps and shows no gap, so the first frame after the loss
  // (6.1 km/h on) is a jump by every measure and dropped. The node clock stands still (a stalled
  // sim clock) while frames flow; every frame sent since the last accepted one still adds its
  // period, so the true speed is taken again 14 frames later without the clock moving (by
  // arrival time alone it would stay dropped, and the state stale, until the clock moved).
  VehicleStateTracker tracker(coms_codec(), options());
  Ecu ecu;
  tracker.start(0ns);
  const auto truth = [](int k) { return 10.0 + k * kRampStepKmh; };
  ASSERT_TRUE(tracker.on_frame(ecu.speed(truth(0), frame_time(0)), 5ms));
  for (int k = 1; k <= 16; ++k) ecu.speed(truth(k), frame_time(k));  // lost
  int accepted_at = -1;
  for (int k = 17; k < 40 && accepted_at < 0; ++k) {
    if (tracker.on_frame(ecu.speed(truth(k), frame_time(k)), 5ms)) accepted_at = k;
  }
  // (k − 16) · 0.72 + 1 ≥ k · 0.36 km/h first at k = 30.
  EXPECT_EQ(accepted_at, 30);
  EXPECT_EQ(tracker.counters().implausible_speeds, 13u);
  EXPECT_EQ(tracker.counters().frames_lost, 0u) << "the wrapped counter hid the loss";
}

TEST(VehicleStateTracker, HasNoPerFramePeriodWhenTheDbcGivesNone) {
  can::DbcDatabase db = can::load_dbc(config("coms.dbc"));
  for (can::Message& m : db.messages) m.attributes.erase("GenMsgCycleTime");  // the default is 0
  VehicleStateTracker tracker(can::DbcCodec(std::move(db), can::load_check_config(config("coms_checks.yaml"))),
                              options());
  EXPECT_EQ(tracker.speed_frame_period(), 0ns);
  TrackerOptions given = options();
  given.speed_frame_period = 10ms;
  EXPECT_EQ(VehicleStateTracker(coms_codec(), given).speed_frame_period(), 10ms) << "an explicit period wins";
}

TEST(VehicleStateTracker, PlausibilityChecksCanBeTurnedOff) {
  TrackerOptions o = options();
  o.max_speed_kmh = 0;
  o.max_accel_mps2 = 0;
  VehicleStateTracker tracker(coms_codec(), o);
  Ecu ecu;
  tracker.start(0ns);
  ASSERT_TRUE(tracker.on_frame(ecu.speed(10.0, frame_time(0)), frame_time(0)));
  EXPECT_TRUE(tracker.on_frame(ecu.speed(200.0, frame_time(1)), frame_time(1)));
  EXPECT_EQ(tracker.counters().implausible_speeds, 0u);
}

TEST(VehicleStateTracker, RejectsASignalTheDatabaseDoesNotHave) {
  TrackerOptions o = options();
  o.speed_signal = "WHEEL_SPEED_FL";
  try {
    VehicleStateTracker tracker(coms_codec(), o);
    FAIL() << "expected TrackerConfigError";
  } catch (const TrackerConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("speed_signal = 'WHEEL_SPEED_FL': no message in"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("coms.dbc"), std::string::npos) << e.what();
  }
}

TEST(VehicleStateTracker, RejectsANonPositiveStaleTimeout) {
  TrackerOptions o = options();
  o.stale_timeout = 0ns;
  EXPECT_THROW(VehicleStateTracker(coms_codec(), o), TrackerConfigError);
  o = options(-0.1);
  EXPECT_THROW(VehicleStateTracker(coms_codec(), o), TrackerConfigError);
}

}  // namespace
}  // namespace ddc::vehicle_can_adapter
