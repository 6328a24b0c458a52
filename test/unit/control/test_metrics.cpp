#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "control_test_support.hpp"
#include "ddc/control/controller.hpp"
#include "ddc/control/metrics.hpp"

namespace ddc::control {
namespace {

using test::error_message;

constexpr double kTargetKmh = 10.0;
constexpr double kBand10 = 0.10;  // ±1 km/h at 10 km/h
constexpr double kTol = 1e-12;

/// Sample times 0, 1, 2, … s, one per speed sample.
std::vector<double> unit_times(std::size_t n) {
  std::vector<double> t_s(n);
  for (std::size_t k = 0; k < n; ++k) t_s[k] = static_cast<double>(k);
  return t_s;
}

std::optional<double> t_conv_of(const std::vector<double>& v_kmh) {
  return t_conv(unit_times(v_kmh.size()), v_kmh, kTargetKmh, kBand10);
}

TEST(TConv, IsTheStartOfTheFinalInBandStretch) {
  EXPECT_EQ(t_conv_of({0.0, 5.0, 9.5, 10.2, 10.1, 9.9}), 2.0);
}

TEST(TConv, LeavingTheBandAndReEnteringRestartsIt) {
  EXPECT_EQ(t_conv_of({0.0, 9.5, 11.5, 10.5, 10.0, 10.0}), 3.0);
}

TEST(TConv, IsNulloptWhenTheRunEndsOutsideTheBand) {
  EXPECT_EQ(t_conv_of({0.0, 9.5, 10.0, 12.0}), std::nullopt);
  EXPECT_EQ(t_conv_of({0.0, 1.0, 2.0}), std::nullopt);
}

TEST(TConv, BandEdgesAreInside) {
  EXPECT_EQ(t_conv_of({0.0, 11.0, 9.0}), 1.0);
  EXPECT_EQ(t_conv_of({0.0, std::nextafter(11.0, 12.0), 9.0}), 2.0);
  const std::vector<double> v_kmh = {6.5, 6.0, 4.0};  // 5 km/h ± 20 % = [4, 6]
  EXPECT_EQ(t_conv(unit_times(3), v_kmh, 5.0, 0.20), 1.0);
}

TEST(TConv, OnlyTheLastSampleInsideGivesThatSamplesTime) {
  EXPECT_EQ(t_conv_of({0.0, 5.0, 10.0}), 2.0);
}

TEST(TConv, IsOnTheClockOfTheGivenTimes) {
  const std::vector<double> t_s = {0.2, 0.4, 0.6};
  const std::vector<double> v_kmh = {10.0, 10.0, 10.0};
  EXPECT_EQ(t_conv(t_s, v_kmh, kTargetKmh, kBand10), 0.2);
}

TEST(TConv, RejectsMismatchedEmptyOrBadInput) {
  const std::vector<double> three = {0.0, 1.0, 2.0};
  const std::vector<double> two = {0.0, 1.0};
  const std::vector<double> none;
  EXPECT_EQ(error_message([&] { t_conv(three, two, kTargetKmh, kBand10); }),
            "t_conv: t_s has 3 samples but v_kmh has 2");
  EXPECT_EQ(error_message([&] { t_conv(none, none, kTargetKmh, kBand10); }),
            "t_conv: t_s is empty");
  EXPECT_EQ(error_message([&] { t_conv(three, three, 0.0, kBand10); }),
            "t_conv: target_kmh = 0: must be > 0");
  EXPECT_EQ(error_message([&] { t_conv(three, three, kTargetKmh, -0.1); }),
            "t_conv: band_fraction = -0.1: must be > 0");
  const std::vector<double> repeated_time = {0.0, 1.0, 1.0};
  EXPECT_EQ(error_message([&] { t_conv(repeated_time, three, kTargetKmh, kBand10); }),
            "t_conv: t_s[2] = 1: must be after t_s[1] (1)");
  const std::vector<double> with_nan = {0.0, std::numeric_limits<double>::quiet_NaN(), 2.0};
  EXPECT_EQ(error_message([&] { t_conv(three, with_nan, kTargetKmh, kBand10); }),
            "t_conv: v_kmh[1] = nan: must be finite");
}

TEST(Overshoot, IsTheLargestExcessInPercentOfTarget) {
  const std::vector<double> v_kmh = {0.0, 5.0, 12.0, 11.0, 10.0};
  EXPECT_NEAR(overshoot_pct(v_kmh, kTargetKmh), 20.0, kTol);
}

TEST(Overshoot, IsZeroWhenNeverAboveTheTarget) {
  const std::vector<double> v_kmh = {0.0, 5.0, 9.9, 10.0};
  EXPECT_DOUBLE_EQ(overshoot_pct(v_kmh, kTargetKmh), 0.0);
}

TEST(Overshoot, RejectsEmptyInput) {
  EXPECT_EQ(error_message([&] { overshoot_pct({}, kTargetKmh); }), "overshoot_pct: v_kmh is empty");
}

TEST(RmsAfterConvergence, CoversTheSamplesFromTConvToTheEnd) {
  const std::vector<double> v_kmh = {0.0, 12.0, 10.5, 9.5, 10.0};  // converged at t = 2
  const auto rms = rms_after_convergence_kmh(unit_times(v_kmh.size()), v_kmh, kTargetKmh, kBand10);
  ASSERT_TRUE(rms.has_value());
  EXPECT_NEAR(*rms, std::sqrt((0.25 + 0.25 + 0.0) / 3.0), kTol);
}

TEST(RmsAfterConvergence, IsNulloptWhenNeverConverged) {
  const std::vector<double> v_kmh = {0.0, 10.0, 12.0};
  EXPECT_EQ(rms_after_convergence_kmh(unit_times(v_kmh.size()), v_kmh, kTargetKmh, kBand10),
            std::nullopt);
}

TEST(TotalVariation, SumsAbsoluteCommandChanges) {
  const std::vector<double> u_deg = {0.0, 2.0, 1.0, 4.0};
  EXPECT_DOUBLE_EQ(total_variation(u_deg), 6.0);
}

TEST(TotalVariation, IsZeroForFewerThanTwoSamples) {
  EXPECT_DOUBLE_EQ(total_variation({}), 0.0);
  const std::vector<double> one = {12.0};
  EXPECT_DOUBLE_EQ(total_variation(one), 0.0);
}

TEST(TotalVariation, RejectsNonFiniteCommands) {
  const std::vector<double> u_deg = {std::numeric_limits<double>::infinity(), 1.0};
  EXPECT_EQ(error_message([&] { total_variation(u_deg); }),
            "total_variation: u_deg[0] = inf: must be finite");
}

}  // namespace
}  // namespace ddc::control
