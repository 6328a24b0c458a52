// The muscle adapter's command shaping and joint state estimation, in simulated time.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/muscle_actuator_adapter/joint_state_estimator.hpp"
#include "ddc/muscle_actuator_adapter/muscle_command_shaper.hpp"

namespace ddc::muscle {
namespace {

using namespace std::chrono_literals;

constexpr double kRateDps = 10.0;
constexpr double kTensionLimitN = 100.0;
constexpr Nanos kTimeout = 500ms;
constexpr Nanos kStep = 100ms;  // 1° per update at kRateDps

/// Two muscles over 0..20°: "a" lengthens (1 → 2 → 4 m), "b" shortens (2 → 1 → 0.5 m) as the
/// angle grows; slopes 0.1/0.2 and 0.1/0.05 m/deg, so every value is checkable by hand.
MuscleCommandMapper hand_mapper() {
  return MuscleCommandMapper(JointMuscleTable({"a", "b"}, {0.0, 10.0, 20.0}, {{1.0, 2.0}, {2.0, 1.0}, {4.0, 0.5}}),
                             {0.0, 0.0});
}

ShaperOptions hand_options() {
  ShaperOptions o;
  o.joint_min_deg = 0.0;
  o.joint_max_deg = 20.0;
  o.max_rate_dps = kRateDps;
  o.tension_limit_n = {kTensionLimitN, kTensionLimitN};
  o.command_timeout = kTimeout;
  return o;
}

struct Lengths {
  std::array<double, 2> m{};
};

Lengths update(MuscleCommandShaper& s, Nanos now, std::vector<double> tension = {}) {
  Lengths l;
  EXPECT_TRUE(s.update(now, tension, l.m)) << "no output at t = " << now.count() << " ns";
  return l;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(MuscleCommandShaper, SendsNothingBeforeTheFirstCommand) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  std::array<double, 2> out{-1, -1};
  EXPECT_FALSE(s.update(0ns, {}, out));
  EXPECT_EQ(out[0], -1);
}

TEST(MuscleCommandShaper, UnseededFirstCommandStartsAtItsTableLengths) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  EXPECT_EQ(s.set_command(10.0, 0ns, 0ns).verdict, CommandResult::Verdict::kAccepted);
  const Lengths l = update(s, 0ns);
  EXPECT_DOUBLE_EQ(l.m[0], 2.0);
  EXPECT_DOUBLE_EQ(l.m[1], 1.0);
}

TEST(MuscleCommandShaper, RateLimitMovesTheJointAtMostMaxRatePerSecond) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.seed(0.0);
  s.set_command(15.0, 0ns, 0ns);
  Lengths l = update(s, 0ns);
  EXPECT_DOUBLE_EQ(s.output_deg(), 0.0) << "starts where the joint is";
  EXPECT_DOUBLE_EQ(l.m[0], 1.0);
  l = update(s, kStep);
  EXPECT_NEAR(s.output_deg(), 1.0, 1e-12);
  EXPECT_NEAR(l.m[0], 1.1, 1e-12);
  EXPECT_NEAR(l.m[1], 1.9, 1e-12);
  l = update(s, 350ms);
  EXPECT_NEAR(s.output_deg(), 3.5, 1e-12);
  s.set_command(15.0, 4900ms, 4900ms);  // the controller repeats it, so it stays fresh
  l = update(s, 5s);
  EXPECT_NEAR(s.output_deg(), 15.0, 1e-12) << "reaches the target and stops there";
  EXPECT_NEAR(l.m[0], 3.0, 1e-12);
  EXPECT_NEAR(l.m[1], 0.75, 1e-12);
}

TEST(MuscleCommandShaper, ClampsAnOverRangeCommandAndSaysSo) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  const CommandResult high = s.set_command(35.0, 0ns, 0ns);
  EXPECT_EQ(high.verdict, CommandResult::Verdict::kClamped);
  EXPECT_DOUBLE_EQ(high.target_deg, 20.0);
  const Lengths l = update(s, 0ns);
  EXPECT_DOUBLE_EQ(l.m[0], 4.0);
  EXPECT_DOUBLE_EQ(l.m[1], 0.5);
  const CommandResult low = s.set_command(-3.0, 0ns, 0ns);
  EXPECT_EQ(low.verdict, CommandResult::Verdict::kClamped);
  EXPECT_DOUBLE_EQ(low.target_deg, 0.0);
}

TEST(MuscleCommandShaper, TensionLimitStopsShorteningOnlyThatMuscle) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.seed(0.0);
  s.set_command(10.0, 0ns, 0ns);
  update(s, 0ns);
  const std::vector<double> b_over_limit = {50.0, kTensionLimitN + 1};
  Lengths l = update(s, kStep, b_over_limit);
  EXPECT_NEAR(l.m[0], 1.1, 1e-12) << "a lengthens as commanded";
  EXPECT_DOUBLE_EQ(l.m[1], 2.0) << "b would shorten to 1.9 but is over its limit";
  EXPECT_FALSE(s.tension_limited(0));
  EXPECT_TRUE(s.tension_limited(1));
  EXPECT_EQ(s.tension_limited_count(), 1u);
  l = update(s, 2 * kStep, b_over_limit);
  EXPECT_DOUBLE_EQ(l.m[1], 2.0);

  // Commanded back, b lengthens: the limit only forbids shortening.
  s.set_command(0.0, 2 * kStep, 2 * kStep);
  update(s, 3 * kStep, b_over_limit);  // 2° → 1°: b's table length 1.9 < 2.0 still
  l = update(s, 4 * kStep, b_over_limit);
  EXPECT_NEAR(s.output_deg(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(l.m[1], 2.0);
  s.set_command(-5.0, 4 * kStep, 4 * kStep);
  EXPECT_FALSE(s.tension_limited(0));
}

TEST(MuscleCommandShaper, MuscleReleasedFromTheLimitCatchesUpAtTheRateLimit) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.seed(0.0);
  s.set_command(5.0, 0ns, 0ns);
  update(s, 0ns);
  for (int k = 1; k <= 5; ++k) update(s, k * kStep, {0.0, 2 * kTensionLimitN});
  EXPECT_NEAR(s.output_deg(), 5.0, 1e-12);
  // b is 0.5 m long of its 1.5 m target; released, it moves by at most its steepest slope
  // (0.1 m/deg) × 10 deg/s × 0.1 s = 0.1 m per update.
  Lengths l = update(s, 6 * kStep, {0.0, 0.0});
  EXPECT_NEAR(l.m[1], 1.9, 1e-12);
  EXPECT_FALSE(s.tension_limited(1));
  for (int k = 7; k <= 11; ++k) l = update(s, k * kStep, {0.0, 0.0});
  EXPECT_NEAR(l.m[1], 1.5, 1e-12);
}

TEST(MuscleCommandShaper, IgnoresTheTensionLimitWhenNoTensionIsKnown) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.seed(0.0);
  s.set_command(10.0, 0ns, 0ns);
  update(s, 0ns);
  const Lengths l = update(s, kStep, {});
  EXPECT_NEAR(l.m[1], 1.9, 1e-12);
}

TEST(MuscleCommandShaper, RefusesACommandOlderThanTheTimeout) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  const CommandResult r = s.set_command(10.0, 0ns, kTimeout + 1ms);
  EXPECT_EQ(r.verdict, CommandResult::Verdict::kStale);
  std::array<double, 2> out{};
  EXPECT_FALSE(s.update(kTimeout + 1ms, {}, out)) << "a stale command must not start the output";
}

TEST(MuscleCommandShaper, DoesNotReplayAnExpiredCommandAfterAGap) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.seed(0.0);
  s.set_command(20.0, 0ns, 0ns);
  for (int k = 0; k <= 5; ++k) update(s, k * kStep);
  EXPECT_NEAR(s.output_deg(), 5.0, 1e-12);
  EXPECT_FALSE(s.command_expired()) << "500 ms old is not older than the 500 ms timeout";

  // The controller went quiet: the output holds where it is instead of finishing the move.
  for (int k = 6; k <= 20; ++k) update(s, k * kStep);
  EXPECT_TRUE(s.command_expired());
  EXPECT_NEAR(s.output_deg(), 5.0, 1e-12);

  // Commands queued during the gap arrive late and are refused; a fresh one moves on from 5°.
  EXPECT_EQ(s.set_command(20.0, 300ms, 2s).verdict, CommandResult::Verdict::kStale);
  update(s, 2s);
  EXPECT_NEAR(s.output_deg(), 5.0, 1e-12);
  EXPECT_EQ(s.set_command(0.0, 2s, 2s).verdict, CommandResult::Verdict::kAccepted);
  EXPECT_FALSE(s.command_expired());
  update(s, 2s + kStep);
  EXPECT_NEAR(s.output_deg(), 4.0, 1e-12);
}

TEST(MuscleCommandShaper, WithAReleaseAngleAnExpiredCommandReleasesAtTheRateLimit) {
  ShaperOptions o = hand_options();
  o.release_deg = 0.0;
  MuscleCommandShaper s(hand_mapper(), o);
  s.seed(0.0);
  s.set_command(20.0, 0ns, 0ns);
  for (int k = 0; k <= 5; ++k) update(s, k * kStep);
  ASSERT_NEAR(s.output_deg(), 5.0, 1e-12) << "pressing up to the timeout (1 deg per step)";
  EXPECT_FALSE(s.command_expired());
  // The command is older than 0.5 s from the next update on: the joint returns to 0 deg at
  // the rate limit, 1 deg per step, and stays there.
  update(s, 6 * kStep);
  EXPECT_TRUE(s.command_expired());
  EXPECT_NEAR(s.output_deg(), 4.0, 1e-12);
  for (int k = 7; k <= 20; ++k) update(s, k * kStep);
  EXPECT_NEAR(s.output_deg(), 0.0, 1e-12);
  // A release angle outside the joint range is refused at construction.
  o.release_deg = 30.0;
  EXPECT_THROW(MuscleCommandShaper(hand_mapper(), o), ShaperConfigError);
}

TEST(MuscleCommandShaper, ResetForgetsTheCommand) {
  MuscleCommandShaper s(hand_mapper(), hand_options());
  s.set_command(10.0, 0ns, 0ns);
  update(s, 0ns);
  s.reset();
  std::array<double, 2> out{};
  EXPECT_FALSE(s.update(kStep, {}, out));
}

TEST(MuscleCommandShaper, RejectsAJointRangeOutsideTheTable) {
  ShaperOptions o = hand_options();
  o.joint_max_deg = 25.0;
  EXPECT_EQ(message_of([&] { MuscleCommandShaper(hand_mapper(), o); }),
            "joint range [0, 25] deg: outside the table's range [0, 20] deg");
}

TEST(MuscleCommandShaper, RejectsBadLimits) {
  ShaperOptions o = hand_options();
  o.max_rate_dps = 0.0;
  EXPECT_EQ(message_of([&] { MuscleCommandShaper(hand_mapper(), o); }), "max_rate_dps = 0: must be finite and > 0");
  o = hand_options();
  o.tension_limit_n = {100.0};
  EXPECT_EQ(message_of([&] { MuscleCommandShaper(hand_mapper(), o); }),
            "tension_limit_n has 1 values: the table has 2 muscles");
  o = hand_options();
  o.tension_limit_n = {100.0, -1.0};
  EXPECT_EQ(message_of([&] { MuscleCommandShaper(hand_mapper(), o); }),
            "tension_limit_n[1] = -1: must be finite and > 0");
  o = hand_options();
  o.joint_min_deg = 10.0;
  o.joint_max_deg = 10.0;
  EXPECT_THROW(MuscleCommandShaper(hand_mapper(), o), ShaperConfigError);
}

TEST(JointStateEstimator, VelocityIsTheFilteredEncoderDerivative) {
  // tau = 30 ms, 10 ms samples: alpha = 0.25; a 50 deg/s ramp gives 50 · (1 − 0.75^k).
  JointStateEstimator e(hand_mapper(), 0.03);
  const std::array<double, 2> lengths{1.0, 2.0};
  EXPECT_DOUBLE_EQ(e.update(3.0, lengths, 0ms).velocity_dps, 0.0);
  for (int k = 1; k <= 20; ++k) {
    const JointEstimate j = e.update(3.0 + 0.5 * k, lengths, k * 10ms);
    EXPECT_NEAR(j.velocity_dps, 50.0 * (1.0 - std::pow(0.75, k)), 1e-9) << "sample " << k;
    EXPECT_DOUBLE_EQ(j.position_deg, 3.0 + 0.5 * k);
  }
  e.reset();
  EXPECT_DOUBLE_EQ(e.update(20.0, lengths, 1s).velocity_dps, 0.0);
}

TEST(JointStateEstimator, AngleFromMusclesInvertsTheTable) {
  JointStateEstimator e(hand_mapper(), 0.0);
  const std::array<double, 2> lengths{3.0, 0.75};  // 15° on the hand table
  EXPECT_NEAR(e.update(0.0, lengths, 0ns).position_from_muscles_deg, 15.0, 1e-12);
}

TEST(JointStateEstimator, RejectsANegativeTau) { EXPECT_THROW(JointStateEstimator(hand_mapper(), -1.0), std::invalid_argument); }

TEST(MuscleAdapterRoundTrip, ShippedTableAngleToLengthsToAngleWithinBound) {
  const std::string path = std::string(DDC_CONFIG_DIR) + "/joint_muscle_table.yaml";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not generated yet (ddc_experiment make-table)";
  const JointMuscleTable table = JointMuscleTable::load(path);
  // The pretension of config/plant.yaml: the command is table − pretension, the estimate adds it back.
  const MuscleCommandMapper mapper(table, {0.005555, 0.002, 0.002});
  MuscleCommandShaper shaper(mapper, [&] {
    ShaperOptions o;
    o.joint_min_deg = table.min_angle_deg();
    o.joint_max_deg = table.max_angle_deg();
    o.tension_limit_n = {700.0, 700.0, 700.0};
    return o;
  }());
  JointStateEstimator estimator(mapper, 0.0);
  constexpr double kBoundDeg = 1e-6;
  double worst = 0;
  std::vector<double> lengths(table.muscle_count());
  for (double angle = table.min_angle_deg(); angle <= table.max_angle_deg(); angle += 0.37) {
    shaper.reset();
    shaper.set_command(angle, 0ns, 0ns);
    ASSERT_TRUE(shaper.update(0ns, {}, lengths));
    const double back = estimator.update(angle, lengths, 0ns).position_from_muscles_deg;
    worst = std::max(worst, std::abs(back - angle));
  }
  EXPECT_LT(worst, kBoundDeg);
}

}  // namespace
}  // namespace ddc::muscle
