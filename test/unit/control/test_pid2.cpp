#include <gtest/gtest.h>

#include "control_test_support.hpp"
#include "ddc/control/pid2.hpp"

namespace ddc::control {
namespace {

using test::error_message;
using test::kExactTol;
using test::Ticker;

constexpr double kInitialDeg = 12.0;
constexpr double kTargetKmh = 5.0;

Pid2Params hand_params(double kp, double kd) {
  Pid2Params params;
  params.kp = kp;
  params.kd = kd;
  params.t_delay_s = 2.0;
  params.initial_deg = kInitialDeg;
  return params;
}

TEST(Pid2, FollowsTheIncrementalFormOnAHandComputedSequence) {
  Pid2 pid(hand_params(1.0, 0.5));
  Ticker ticker(pid);
  // Tick 0: a_target = (5 − 0)/2 = 2.5, a = 0, e_a = 2.5 km/h/s; first tick: no Δe_a term.
  //         u = 12 + 1·2.5·0.2 = 12.5
  EXPECT_NEAR(ticker.step(0.0, kTargetKmh, 0.0), 12.5, kExactTol);
  // Tick 1: a_target = 2, a = 0.5 m/s² = 1.8 km/h/s, e_a = 0.2; Δe_a = −2.3.
  //         u = 12.5 + 1·0.2·0.2 + 0.5·(−2.3) = 11.39
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh, 0.5), 11.39, kExactTol);
  // Tick 2: a_target = 1.5, a = 0, e_a = 1.5; Δe_a = 1.3.  u = 11.39 + 0.3 + 0.65 = 12.34
  EXPECT_NEAR(ticker.step(2.0, kTargetKmh, 0.0), 12.34, kExactTol);
}

TEST(Pid2, ConvertsTheMeasuredAccelerationFromMetresPerSecondSquared) {
  Pid2 pid(hand_params(1.0, 0.0));
  Ticker ticker(pid);
  // On target, a = 1 m/s² = 3.6 km/h/s: e_a = −3.6, u = 12 − 3.6·0.2 = 11.28.
  EXPECT_NEAR(ticker.step(kTargetKmh, kTargetKmh, 1.0), 11.28, kExactTol);
}

TEST(Pid2, DerivativeTermMovesTheCommandByGainTimesErrorChange) {
  Pid2 pid(hand_params(0.0, 1.0));
  Ticker ticker(pid);
  EXPECT_DOUBLE_EQ(ticker.step(0.0, kTargetKmh), kInitialDeg);  // first tick: no derivative
  EXPECT_DOUBLE_EQ(ticker.step(0.0, kTargetKmh), kInitialDeg);  // e_a unchanged
  EXPECT_NEAR(ticker.step(2.0, kTargetKmh), kInitialDeg - 1.0, kExactTol);  // e_a 2.5 → 1.5
}

TEST(Pid2, ClampsTheIntegralAtTheUpperLimitAndLeavesItWhenTheErrorReverses) {
  Pid2Params params = hand_params(10.0, 0.0);
  params.t_delay_s = 1.0;
  Pid2 pid(params);
  Ticker ticker(pid);
  // e_a = 50 km/h/s: +100° per tick, clamped at 50°.
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(ticker.step(0.0, 50.0), 50.0);
  // e_a = −10: −20°, from 50° (an unclamped integral would be at 512°).
  EXPECT_NEAR(ticker.step(60.0, 50.0), 30.0, kExactTol);
}

TEST(Pid2, ClampsTheIntegralAtTheLowerLimit) {
  Pid2Params params = hand_params(10.0, 0.0);
  params.t_delay_s = 1.0;
  Pid2 pid(params);
  Ticker ticker(pid);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(ticker.step(20.0, kTargetKmh), 0.0);
  EXPECT_NEAR(ticker.step(4.0, kTargetKmh), 2.0, kExactTol);  // e_a = 1: +10·1·0.2
}

TEST(Pid2, ResetRestoresTheInitialCommand) {
  Pid2 pid(hand_params(1.0, 0.5));
  Ticker ticker(pid);
  for (int k = 0; k < 5; ++k) ticker.step(0.0, kTargetKmh);
  pid.reset();
  ticker.restart();
  EXPECT_NEAR(ticker.step(0.0, kTargetKmh), 12.5, kExactTol);
}

TEST(Pid2, RejectsATickTimeThatGoesBack) {
  Pid2 pid(hand_params(1.0, 0.5));
  Ticker ticker(pid);
  ticker.step_at(2.0, 0.0, kTargetKmh);
  EXPECT_EQ(error_message([&] { ticker.step_at(1.5, 0.0, kTargetKmh); }),
            "pid2: ctx.time_s = 1.5: must be after the previous tick (2)");
}

TEST(Pid2Params, DefaultsAreValid) { EXPECT_NO_THROW(Pid2Params{}.validate()); }

TEST(Pid2Params, RejectsBadFieldsNamingFieldAndValue) {
  Pid2Params params;
  params.t_delay_s = 0.0;
  EXPECT_EQ(error_message([&] { Pid2{params}; }), "pid2.t_delay_s = 0: must be > 0");
  params = Pid2Params{};
  params.kd = -0.1;
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid2.kd = -0.1: must be >= 0");
  params = Pid2Params{};
  params.initial_deg = 60.0;
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid2.initial_deg = 60: must be in [0, 50]");
}

}  // namespace
}  // namespace ddc::control
