#include <gtest/gtest.h>

#include <limits>

#include "control_test_support.hpp"
#include "ddc/control/state_estimator.hpp"

namespace ddc::control {
namespace {

using test::error_message;
using test::kExactTol;
using test::kPeriodS;

constexpr double kContactDeg = 12.0;

TEST(StateEstimator, FirstUpdateReportsZeroDerivatives) {
  StateEstimator estimator;
  const ControlState state = estimator.update(4.0, kContactDeg, kPeriodS);
  EXPECT_DOUBLE_EQ(state.speed_kmh, 4.0);
  EXPECT_DOUBLE_EQ(state.ankle_deg, kContactDeg);
  EXPECT_DOUBLE_EQ(state.accel_mps2, 0.0);
  EXPECT_DOUBLE_EQ(state.ankle_vel_dps, 0.0);
}

TEST(StateEstimator, DifferencesAtTheControlRateInStreamUnits) {
  StateEstimator estimator;
  estimator.update(0.0, kContactDeg, kPeriodS);
  // +3.6 km/h in 0.2 s = 1 m/s in 0.2 s = 5 m/s²; +1° in 0.2 s = 5 °/s.
  const ControlState state = estimator.update(3.6, kContactDeg + 1.0, kPeriodS);
  EXPECT_NEAR(state.accel_mps2, 5.0, kExactTol);
  EXPECT_NEAR(state.ankle_vel_dps, 5.0, kExactTol);
}

TEST(StateEstimator, UsesTheGivenIntervalNotANominalOne) {
  StateEstimator estimator;
  estimator.update(10.0, 20.0, kPeriodS);
  const ControlState state = estimator.update(8.2, 18.0, 0.5);  // −1.8 km/h, −2° in 0.5 s
  EXPECT_NEAR(state.accel_mps2, -1.0, kExactTol);
  EXPECT_NEAR(state.ankle_vel_dps, -4.0, kExactTol);
}

TEST(StateEstimator, ResetMakesTheNextUpdateAFirstTick) {
  StateEstimator estimator;
  estimator.update(0.0, kContactDeg, kPeriodS);
  estimator.reset();
  const ControlState state = estimator.update(7.2, 30.0, kPeriodS);
  EXPECT_DOUBLE_EQ(state.accel_mps2, 0.0);
  EXPECT_DOUBLE_EQ(state.ankle_vel_dps, 0.0);
}

TEST(StateEstimator, RejectsNonPositiveInterval) {
  StateEstimator estimator;
  EXPECT_EQ(error_message([&] { estimator.update(1.0, kContactDeg, 0.0); }),
            "StateEstimator: dt_s = 0: must be > 0");
  EXPECT_EQ(error_message([&] { estimator.update(1.0, kContactDeg, -0.2); }),
            "StateEstimator: dt_s = -0.2: must be > 0");
}

TEST(StateEstimator, RejectedUpdateLeavesThePreviousSampleInPlace) {
  StateEstimator estimator;
  estimator.update(0.0, kContactDeg, kPeriodS);
  EXPECT_THROW(estimator.update(99.0, 99.0, 0.0), ControlError);
  const ControlState state = estimator.update(3.6, kContactDeg, kPeriodS);
  EXPECT_NEAR(state.accel_mps2, 5.0, kExactTol);  // differenced against 0 km/h, not 99
}

TEST(StateEstimator, RejectsNonFiniteSamples) {
  StateEstimator estimator;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_message([&] { estimator.update(nan, kContactDeg, kPeriodS); }),
            "StateEstimator: speed_kmh = nan: must be finite");
  EXPECT_EQ(error_message(
                [&] { estimator.update(1.0, std::numeric_limits<double>::infinity(), kPeriodS); }),
            "StateEstimator: ankle_deg = inf: must be finite");
}

}  // namespace
}  // namespace ddc::control
