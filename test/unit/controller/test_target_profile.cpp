// TargetProfile: the controller/target profiles as functions of node time (components/controller).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ddc/control/controller.hpp"
#include "ddc/controller/target_profile.hpp"

namespace {

using ddc::controller::min_jerk_blend;
using ddc::controller::TargetProfile;

constexpr double kMaxKmh = 20.0;
constexpr double kStartS = 100.0;  // the message stamp in node time
constexpr double kCurrentKmh = 8.0;
constexpr std::uint8_t kConstant = 0, kSteps = 1, kRamp = 2, kMinJerkStop = 3;

TargetProfile profile(std::uint8_t kind, std::vector<double> values, double current_kmh = kCurrentKmh) {
  return TargetProfile::from_message(kind, values, kStartS, current_kmh, kMaxKmh);
}

std::string error_of(std::uint8_t kind, std::vector<double> values) {
  try {
    profile(kind, std::move(values));
  } catch (const ddc::control::ControlError& e) {
    return e.what();
  }
  ADD_FAILURE() << "profile " << int(kind) << " accepted";
  return {};
}

TEST(TargetProfile, ConstantHoldsItsValueAtEveryTime) {
  const TargetProfile p = profile(kConstant, {5.0});
  for (double t : {0.0, kStartS - 10, kStartS, kStartS + 1e6}) EXPECT_DOUBLE_EQ(p.at(t), 5.0);
  EXPECT_DOUBLE_EQ(TargetProfile::constant(7.5, kMaxKmh).at(-3.0), 7.5);
}

TEST(TargetProfile, StepsHoldThePreviousTargetBeforeT0AndEachValueFromItsTime) {
  const TargetProfile p = profile(kSteps, {1.0, 5.0, 3.0, 10.0, 6.0, 0.0});
  EXPECT_DOUBLE_EQ(p.at(kStartS), kCurrentKmh) << "before t0";
  EXPECT_DOUBLE_EQ(p.at(kStartS + 0.999), kCurrentKmh);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 1.0), 5.0) << "at t0";
  EXPECT_DOUBLE_EQ(p.at(kStartS + 2.5), 5.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 3.0), 10.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 5.9), 10.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 6.0), 0.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 600.0), 0.0) << "after the last step";
}

TEST(TargetProfile, RampIsLinearFromItsStartAndHoldsItsEnds) {
  const TargetProfile p = profile(kRamp, {2.0, 10.0, 4.0});
  EXPECT_DOUBLE_EQ(p.at(kStartS - 1.0), 2.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS), 2.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 1.0), 4.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 3.0), 8.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 4.0), 10.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 40.0), 10.0);
  const TargetProfile down = profile(kRamp, {10.0, 0.0, 2.0});
  EXPECT_DOUBLE_EQ(down.at(kStartS + 0.5), 7.5);
}

TEST(TargetProfile, RampOfZeroDurationIsAStepAtItsStart) {
  const TargetProfile p = profile(kRamp, {2.0, 6.0, 0.0});
  EXPECT_DOUBLE_EQ(p.at(kStartS - 0.01), 2.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS), 6.0);
}

TEST(TargetProfile, MinJerkStopGoesFromTheCurrentTargetToZero) {
  constexpr double kDurationS = 4.0;
  const TargetProfile p = profile(kMinJerkStop, {kDurationS});
  EXPECT_DOUBLE_EQ(p.at(kStartS - 1.0), kCurrentKmh);
  EXPECT_DOUBLE_EQ(p.at(kStartS), kCurrentKmh);
  EXPECT_NEAR(p.at(kStartS + kDurationS / 2), kCurrentKmh / 2, 1e-12) << "the blend is symmetric";
  // s(0.25) = 10/64 − 15/256 + 6/1024 = 0.103515625.
  EXPECT_NEAR(p.at(kStartS + 1.0), kCurrentKmh * (1 - 0.103515625), 1e-12);
  EXPECT_DOUBLE_EQ(p.at(kStartS + kDurationS), 0.0);
  EXPECT_DOUBLE_EQ(p.at(kStartS + 100.0), 0.0);
}

TEST(TargetProfile, MinJerkStopHasZeroVelocityAndAccelerationAtBothEnds) {
  constexpr double kDurationS = 2.0;
  constexpr double kH = 1e-4;
  const TargetProfile p = profile(kMinJerkStop, {kDurationS});
  for (double end : {kStartS, kStartS + kDurationS}) {
    const double velocity = (p.at(end + kH) - p.at(end - kH)) / (2 * kH);
    const double accel = (p.at(end + kH) - 2 * p.at(end) + p.at(end - kH)) / (kH * kH);
    EXPECT_NEAR(velocity, 0.0, 1e-6) << "at t = " << end;
    EXPECT_NEAR(accel, 0.0, 1e-2) << "at t = " << end;
  }
  // In the middle it does move: the peak speed of a min-jerk move is 1.875 · distance / duration.
  const double mid = kStartS + kDurationS / 2;
  EXPECT_NEAR((p.at(mid + kH) - p.at(mid - kH)) / (2 * kH), -1.875 * kCurrentKmh / kDurationS, 1e-6);
}

TEST(TargetProfile, MinJerkStopIsMonotone) {
  const TargetProfile p = profile(kMinJerkStop, {3.0});
  double previous = p.at(kStartS);
  for (int i = 1; i <= 3000; ++i) {
    const double v = p.at(kStartS + i * 1e-3);
    EXPECT_LE(v, previous) << "at step " << i;
    previous = v;
  }
  EXPECT_DOUBLE_EQ(previous, 0.0);
}

TEST(TargetProfile, MinJerkBlendIsClampedToItsEnds) {
  EXPECT_DOUBLE_EQ(min_jerk_blend(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(min_jerk_blend(0.0), 0.0);
  EXPECT_DOUBLE_EQ(min_jerk_blend(1.0), 1.0);
  EXPECT_DOUBLE_EQ(min_jerk_blend(2.0), 1.0);
}

TEST(TargetProfile, SampleEvaluatesTheHorizonAtEveryStep) {
  const TargetProfile p = profile(kRamp, {0.0, 10.0, 10.0});
  std::array<double, 5> out{};
  p.sample(kStartS + 0.2, 0.2, out);
  for (std::size_t k = 0; k < out.size(); ++k) EXPECT_NEAR(out[k], 0.2 * (k + 1), 1e-9) << "k = " << k;
}

TEST(TargetProfile, RejectsBadMessagesNamingTheValue) {
  EXPECT_NE(error_of(kConstant, {}).find("needs 1 values, got 0"), std::string::npos);
  EXPECT_NE(error_of(kConstant, {-1.0}).find("values[0] = -1 km/h: must be in [0, 20]"), std::string::npos);
  EXPECT_NE(error_of(kConstant, {25.0}).find("values[0] = 25 km/h"), std::string::npos);
  EXPECT_NE(error_of(kConstant, {std::numeric_limits<double>::quiet_NaN()}).find("not finite"), std::string::npos);
  EXPECT_NE(error_of(kSteps, {1.0, 5.0, 2.0}).find("got 3 values"), std::string::npos);
  EXPECT_NE(error_of(kSteps, {1.0, 5.0, 1.0, 6.0}).find("values[2] = 1 s: step times must increase"),
            std::string::npos);
  EXPECT_NE(error_of(kSteps, {-1.0, 5.0}).find("values[0] = -1 s: must be >= 0"), std::string::npos);
  EXPECT_NE(error_of(kRamp, {1.0, 2.0}).find("PROFILE_RAMP: needs 3 values"), std::string::npos);
  EXPECT_NE(error_of(kRamp, {1.0, 2.0, -1.0}).find("duration must be >= 0"), std::string::npos);
  EXPECT_NE(error_of(kMinJerkStop, {0.0}).find("PROFILE_MIN_JERK_STOP: values[0] = 0 s: duration must be > 0"),
            std::string::npos);
  EXPECT_NE(error_of(7, {1.0}).find("unknown profile 7"), std::string::npos);
}

}  // namespace
