#include <gtest/gtest.h>

#include <array>
#include <limits>

#include "control_test_support.hpp"
#include "ddc/control/pid1.hpp"

namespace ddc::control {
namespace {

using test::error_message;
using test::kExactTol;
using test::Ticker;

constexpr double kTargetKmh = 5.0;
constexpr double kOffsetDeg = 12.0;

/// Gains zeroed except the ones a test sets, so every output is hand-computable.
Pid1Params bare_params() {
  Pid1Params params;
  params.kp = 0.0;
  params.ki = 0.0;
  params.kd = 0.0;
  params.offset_deg = 0.0;
  params.derivative_tau_s = 0.0;
  return params;
}

TEST(Pid1, ProportionalOnlyOutputIsOffsetPlusGainTimesError) {
  Pid1Params params = bare_params();
  params.kp = 2.0;
  params.offset_deg = kOffsetDeg;
  Pid1 pid(params);
  Ticker ticker(pid);
  EXPECT_NEAR(ticker.step(3.0, kTargetKmh), kOffsetDeg + 2.0 * 2.0, kExactTol);
  EXPECT_NEAR(ticker.step(4.0, kTargetKmh), kOffsetDeg + 2.0 * 1.0, kExactTol);
  EXPECT_NEAR(ticker.step(6.0, kTargetKmh), kOffsetDeg - 2.0 * 1.0, kExactTol);
}

TEST(Pid1, IntegralAccumulatesErrorTimesIntervalEveryTick) {
  Pid1Params params = bare_params();
  params.ki = 0.5;
  Pid1 pid(params);
  Ticker ticker(pid);
  // e = 4 km/h, dt = 0.2 s (nominal on the first tick): +0.5·4·0.2 = +0.4° per tick.
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh), 0.4, kExactTol);
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh), 0.8, kExactTol);
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh), 1.2, kExactTol);
  EXPECT_NEAR(pid.integral_deg(), 1.2, kExactTol);
}

TEST(Pid1, IntegrationStepIsTheMeasuredTickSpacing) {
  Pid1Params params = bare_params();
  params.ki = 1.0;
  params.nominal_period_s = 0.5;
  Pid1 pid(params);
  Ticker ticker(pid);
  EXPECT_NEAR(ticker.step_at(10.0, 4.0, kTargetKmh), 0.5, kExactTol);  // first tick: nominal 0.5 s
  EXPECT_NEAR(ticker.step_at(10.25, 4.0, kTargetKmh), 0.75, kExactTol);
  EXPECT_NEAR(ticker.step_at(11.25, 4.0, kTargetKmh), 1.75, kExactTol);
}

TEST(Pid1, AntiWindupStopsIntegratingAtTheUpperLimit) {
  Pid1Params params = bare_params();
  params.ki = 1.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  // e = 10 km/h: +2° per tick reaches u_max = 50° at tick 25, then 10 more ticks saturated.
  constexpr int kTicksToLimit = 25;
  constexpr int kSaturatedTicks = 10;
  double u_deg = 0;
  for (int k = 0; k < kTicksToLimit + kSaturatedTicks; ++k) u_deg = ticker.step(0.0, 10.0);
  EXPECT_DOUBLE_EQ(u_deg, 50.0);
  EXPECT_NEAR(pid.integral_deg(), 50.0, 1e-9);
}

TEST(Pid1, IntegralStopsOnTheLimitWhenTheLastIncrementWouldOvershootIt) {
  Pid1Params params = bare_params();
  params.ki = 1.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  // e = 9 km/h: +1.8° per tick; 27 ticks give 48.6°, the 28th would give 50.4°.
  for (int k = 0; k < 27; ++k) ticker.step(1.0, 10.0);
  EXPECT_NEAR(pid.integral_deg(), 48.6, 1e-9);
  EXPECT_DOUBLE_EQ(ticker.step(1.0, 10.0), 50.0);
  EXPECT_NEAR(pid.integral_deg(), 50.0, 1e-9);
}

TEST(Pid1, LeavesTheUpperLimitOnTheFirstTickTheErrorReverses) {
  Pid1Params params = bare_params();
  params.ki = 1.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  for (int k = 0; k < 40; ++k) ticker.step(0.0, 10.0);
  // e = −1 km/h: −0.2° off the 50° the integral stopped at (it would sit at 80° without
  // anti-windup).
  EXPECT_NEAR(ticker.step(11.0, 10.0), 49.8, 1e-9);
}

TEST(Pid1, AntiWindupHoldsAtTheLowerLimitToo) {
  Pid1Params params = bare_params();
  params.ki = 1.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  for (int k = 0; k < 10; ++k) EXPECT_DOUBLE_EQ(ticker.step(10.0, kTargetKmh), 0.0);
  EXPECT_DOUBLE_EQ(pid.integral_deg(), 0.0);
  EXPECT_NEAR(ticker.step(4.0, kTargetKmh), 0.2, kExactTol);
}

TEST(Pid1, HoldsTheIntegralWhileTheProportionalTermAloneSaturates) {
  Pid1Params params = bare_params();
  params.kp = 100.0;
  params.ki = 1.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  EXPECT_DOUBLE_EQ(ticker.step(6.0, kTargetKmh), 0.0);  // −100° clamped; increment −0.2 not taken
  EXPECT_DOUBLE_EQ(pid.integral_deg(), 0.0);
}

TEST(Pid1, DerivativeOnMeasurementGivesNoKickOnATargetStep) {
  Pid1Params params = bare_params();
  params.kd = 1.0;
  params.offset_deg = 20.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  EXPECT_DOUBLE_EQ(ticker.step(5.0, 5.0), 20.0);
  EXPECT_DOUBLE_EQ(ticker.step(5.0, 10.0), 20.0);  // target +5 km/h in one tick, speed steady
}

TEST(Pid1, DerivativeOpposesARiseInMeasuredSpeed) {
  Pid1Params params = bare_params();
  params.kd = 1.0;
  params.offset_deg = 20.0;
  Pid1 pid(params);
  Ticker ticker(pid);
  ticker.step(5.0, kTargetKmh);
  EXPECT_NEAR(ticker.step(6.0, kTargetKmh), 20.0 - 1.0 * 5.0,
              kExactTol);  // dv/dt = 1/0.2 = 5 km/h/s
}

TEST(Pid1, DerivativeLowPassBlendsByIntervalOverTimeConstantPlusInterval) {
  Pid1Params params = bare_params();
  params.kd = 1.0;
  params.offset_deg = 20.0;
  params.derivative_tau_s = 0.2;  // blend = 0.2 / (0.2 + 0.2) = 0.5
  Pid1 pid(params);
  Ticker ticker(pid);
  ticker.step(5.0, kTargetKmh);
  EXPECT_NEAR(ticker.step(6.0, kTargetKmh), 20.0 - 2.5, kExactTol);   // 0.5 · 5
  EXPECT_NEAR(ticker.step(6.0, kTargetKmh), 20.0 - 1.25, kExactTol);  // 2.5 + 0.5 · (0 − 2.5)
}

TEST(Pid1, OutputIsClampedToTheCommandRange) {
  Pid1Params params = bare_params();
  params.kp = 10.0;
  params.offset_deg = kOffsetDeg;
  Pid1 pid(params);
  Ticker ticker(pid);
  EXPECT_DOUBLE_EQ(ticker.step(0.0, kTargetKmh), 50.0);
  EXPECT_DOUBLE_EQ(ticker.step(10.0, kTargetKmh), 0.0);
}

TEST(Pid1, SlewRateLimitsTheChangeFromTheLastCommand) {
  Pid1Params params = bare_params();
  params.kp = 10.0;
  params.ki = 1.0;
  params.slew_rate_dps = 10.0;  // 2° per 0.2 s tick
  Pid1 pid(params);
  Ticker ticker(pid);  // the first last_command_deg is 0
  EXPECT_NEAR(ticker.step(0.0, kTargetKmh), 2.0, kExactTol);
  EXPECT_NEAR(ticker.step(0.0, kTargetKmh), 4.0, kExactTol);
  EXPECT_NEAR(ticker.step(0.0, kTargetKmh), 6.0, kExactTol);
  EXPECT_DOUBLE_EQ(pid.integral_deg(), 0.0);  // slew-limited upward: no upward integration
}

TEST(Pid1, UsesTheFirstTargetOfTheHorizon) {
  Pid1Params params = bare_params();
  params.kp = 1.0;
  Pid1 pid(params);
  const std::array<double, 2> horizon_kmh = {5.0, 40.0};
  ControlContext ctx;
  ctx.state.speed_kmh = 2.0;
  ctx.target_kmh = horizon_kmh;
  EXPECT_DOUBLE_EQ(pid.step(ctx), 3.0);
}

TEST(Pid1, ResetClearsTheIntegralAndTheTickClock) {
  Pid1Params params = bare_params();
  params.ki = 0.5;
  Pid1 pid(params);
  Ticker ticker(pid);
  for (int k = 0; k < 5; ++k) ticker.step(1.0, kTargetKmh);
  pid.reset();
  ticker.restart();  // time 0 again: accepted after reset
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh), 0.4, kExactTol);
}

TEST(Pid1, SetParamsKeepsTheIntegralSoAGainChangeDoesNotBumpTheOutput) {
  Pid1Params params = bare_params();
  params.ki = 0.5;
  Pid1 pid(params);
  Ticker ticker(pid);
  ticker.step(1.0, kTargetKmh);
  ticker.step(1.0, kTargetKmh);  // integral 0.8°
  params.ki = 1.0;
  pid.set_params(params);
  EXPECT_NEAR(ticker.step(1.0, kTargetKmh), 0.8 + 1.0 * 4.0 * 0.2, kExactTol);
}

TEST(Pid1, RejectsATickTimeThatDoesNotAdvance) {
  Pid1 pid(bare_params());
  Ticker ticker(pid);
  ticker.step_at(1.0, 0.0, kTargetKmh);
  EXPECT_EQ(error_message([&] { ticker.step_at(1.0, 0.0, kTargetKmh); }),
            "pid1: ctx.time_s = 1: must be after the previous tick (1)");
}

TEST(Pid1, RejectsAnEmptyTargetAndNonFiniteState) {
  Pid1 pid(bare_params());
  ControlContext ctx;
  EXPECT_EQ(error_message([&] { pid.step(ctx); }),
            "pid1: ctx.target_kmh is empty: needs >= 1 value");
  const std::array<double, 1> target_kmh = {kTargetKmh};
  ctx.target_kmh = target_kmh;
  ctx.state.speed_kmh = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_message([&] { pid.step(ctx); }),
            "pid1: ctx.state.speed_kmh = nan: must be finite");
}

TEST(Pid1, RejectsANonFiniteTargetAnywhereInTheHorizon) {
  Pid1 pid(bare_params());
  const std::array<double, 2> horizon_kmh = {kTargetKmh, std::numeric_limits<double>::quiet_NaN()};
  ControlContext ctx;
  ctx.target_kmh = horizon_kmh;
  EXPECT_EQ(error_message([&] { pid.step(ctx); }), "pid1: ctx.target_kmh[1] = nan: must be finite");
}

TEST(Pid1Params, DefaultsAreValid) { EXPECT_NO_THROW(Pid1Params{}.validate()); }

TEST(Pid1Params, RejectsANegativeGainNamingFieldAndValue) {
  Pid1Params params;
  params.kp = -1.0;
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid1.kp = -1: must be >= 0");
  EXPECT_EQ(error_message([&] { Pid1{params}; }), "pid1.kp = -1: must be >= 0");
}

TEST(Pid1Params, RejectsNonFiniteAndInvertedLimits) {
  Pid1Params params;
  params.ki = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid1.ki = nan: must be finite");
  params = Pid1Params{};
  params.u_min_deg = 50.0;
  EXPECT_EQ(error_message([&] { params.validate(); }),
            "pid1.u_min_deg = 50: must be < pid1.u_max_deg (50)");
  params = Pid1Params{};
  params.nominal_period_s = 0.0;
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid1.nominal_period_s = 0: must be > 0");
  params = Pid1Params{};
  params.slew_rate_dps = -0.5;
  EXPECT_EQ(error_message([&] { params.validate(); }), "pid1.slew_rate_dps = -0.5: must be >= 0");
}

TEST(Pid1Params, RejectedSetParamsKeepsThePreviousParameters) {
  Pid1 pid(bare_params());
  Pid1Params bad = bare_params();
  bad.kd = -2.0;
  EXPECT_THROW(pid.set_params(bad), ControlError);
  EXPECT_DOUBLE_EQ(pid.params().kd, 0.0);
}

}  // namespace
}  // namespace ddc::control
