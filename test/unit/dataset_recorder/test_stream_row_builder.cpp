// StreamRowBuilder: one stream row per joint command, with differences from control::StateEstimator.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ddc/control/state_estimator.hpp"
#include "ddc/dataset_recorder/files.hpp"
#include "ddc/dataset_recorder/stream_row_builder.hpp"

namespace ddc::dataset_recorder {
namespace {

constexpr double kPeriodS = 0.2;
constexpr std::int64_t kPeriodNs = 200'000'000;
constexpr std::int64_t kOriginNs = 1'000'000'000'000;  // the session start

VehicleStateSample vehicle(std::int64_t stamp_ns, double speed_kmh, bool valid = true) {
  VehicleStateSample s;
  s.stamp_ns = stamp_ns;
  s.speed_kmh = speed_kmh;
  s.valid = valid;
  return s;
}
JointStateSample joint(std::int64_t stamp_ns, double angle_deg) {
  JointStateSample s;
  s.stamp_ns = stamp_ns;
  s.names = {"ankle_pitch"};
  s.position_deg = {angle_deg};
  return s;
}
JointCommandSample command(std::int64_t stamp_ns, double angle_deg) {
  JointCommandSample s;
  s.stamp_ns = stamp_ns;
  s.names = {"ankle_pitch"};
  s.position_deg = {angle_deg};
  return s;
}
ControllerStatusSample status(double target_kmh) {
  ControllerStatusSample s;
  s.mode = "random";
  s.target_kmh = target_kmh;
  return s;
}

StreamBuilderOptions options(double period_s = kPeriodS, double max_age_s = 0.5, double gap_periods = 2.0) {
  StreamBuilderOptions o;
  o.control_period_s = period_s;
  o.max_state_age_s = max_age_s;
  o.gap_periods = gap_periods;
  return o;
}

double speed_at(int k) { return 3.0 + 0.4 * k + 0.05 * k * k; }
double angle_at(int k) { return 10.0 + 2.0 * std::sin(0.7 * k); }
double command_at(int k) { return 12.0 + 0.5 * k; }

TEST(StreamRowBuilder, RowsMatchTheStateEstimatorAtTheControlPeriod) {
  StreamRowBuilder builder(options());
  builder.on_status(status(5.0));
  control::StateEstimator reference;
  for (int k = 0; k < 20; ++k) {
    const std::int64_t t = kOriginNs + 300'000'000 + k * kPeriodNs;
    builder.on_vehicle_state(vehicle(t - 5'000'000, speed_at(k)));
    builder.on_joint_state(joint(t - 2'000'000, angle_at(k)));
    const auto row = builder.on_command(command(t, command_at(k)), kOriginNs);
    ASSERT_TRUE(row) << "tick " << k;
    const control::ControlState expected = reference.update(speed_at(k), angle_at(k), kPeriodS);
    EXPECT_DOUBLE_EQ(row->time_s, 0.3 + 0.2 * k);
    EXPECT_EQ(row->velocity_kmh, expected.speed_kmh);
    EXPECT_EQ(row->acceleration_mps2, expected.accel_mps2) << "tick " << k;
    EXPECT_EQ(row->joint_angle_deg, expected.ankle_deg);
    EXPECT_EQ(row->joint_velocity_dps, expected.ankle_vel_dps) << "tick " << k;
    EXPECT_EQ(row->command_deg, command_at(k));
    EXPECT_EQ(row->target_kmh, 5.0);
  }
  EXPECT_EQ(builder.rows(), 20u);
  EXPECT_EQ(builder.skips().total(), 0u);
  EXPECT_EQ(builder.rows_without_target(), 0u);
}

TEST(StreamRowBuilder, SkipsAndCountsCommandsWhileTheVehicleStateIsMissingOrInvalid) {
  StreamRowBuilder builder(options());
  builder.on_joint_state(joint(kOriginNs, 5.0));
  EXPECT_FALSE(builder.on_command(command(kOriginNs + kPeriodNs, 1.0), kOriginNs));
  EXPECT_EQ(builder.skips().no_vehicle_state, 1u);

  builder.on_vehicle_state(vehicle(kOriginNs + 2 * kPeriodNs, 4.0));
  ASSERT_TRUE(builder.on_command(command(kOriginNs + 2 * kPeriodNs, 1.0), kOriginNs));
  builder.on_vehicle_state(vehicle(kOriginNs + 3 * kPeriodNs, 4.5));
  const auto second = builder.on_command(command(kOriginNs + 3 * kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(second);
  EXPECT_DOUBLE_EQ(second->acceleration_mps2, 0.5 / kPeriodS / 3.6);

  builder.on_vehicle_state(vehicle(kOriginNs + 4 * kPeriodNs, 9.0, /*valid=*/false));
  EXPECT_FALSE(builder.on_command(command(kOriginNs + 4 * kPeriodNs, 1.0), kOriginNs));
  EXPECT_EQ(builder.skips().invalid_vehicle_state, 1u);

  // Valid again: the differences restart instead of spanning the skipped tick.
  builder.on_vehicle_state(vehicle(kOriginNs + 5 * kPeriodNs, 6.0));
  const auto after = builder.on_command(command(kOriginNs + 5 * kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->acceleration_mps2, 0.0);
  EXPECT_EQ(after->joint_velocity_dps, 0.0);
  EXPECT_EQ(builder.estimator_restarts(), 1u);

  // A vehicle/state older than max_state_age_s is as good as none.
  EXPECT_FALSE(builder.on_command(command(kOriginNs + 5 * kPeriodNs + 600'000'000, 1.0), kOriginNs));
  EXPECT_EQ(builder.skips().stale_vehicle_state, 1u);
  EXPECT_EQ(builder.rows(), 3u);
  EXPECT_EQ(builder.skips().total(), 3u);
}

TEST(StreamRowBuilder, SkipsCommandsWithoutAJointStateOrPositionAndTimesThatDoNotIncrease) {
  StreamRowBuilder builder(options());
  builder.on_vehicle_state(vehicle(kOriginNs, 1.0));
  EXPECT_FALSE(builder.on_command(command(kOriginNs, 1.0), kOriginNs));
  EXPECT_EQ(builder.skips().no_joint_state, 1u);
  builder.on_joint_state(joint(kOriginNs, 2.0));
  JointCommandSample empty = command(kOriginNs, 0);
  empty.position_deg.clear();
  EXPECT_FALSE(builder.on_command(empty, kOriginNs));
  EXPECT_EQ(builder.skips().empty_command, 1u);
  ASSERT_TRUE(builder.on_command(command(kOriginNs + kPeriodNs, 1.0), kOriginNs));
  EXPECT_FALSE(builder.on_command(command(kOriginNs + kPeriodNs, 1.0), kOriginNs)) << "a duplicate stamp";
  EXPECT_EQ(builder.skips().time_not_increasing, 1u);
}

TEST(StreamRowBuilder, TakesTheTargetFromStatusThenAConstantTargetElseZeroCounted) {
  StreamRowBuilder builder(options());
  builder.on_vehicle_state(vehicle(kOriginNs, 1.0));
  builder.on_joint_state(joint(kOriginNs, 2.0));
  auto row = builder.on_command(command(kOriginNs + kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->target_kmh, 0.0);
  EXPECT_EQ(builder.rows_without_target(), 1u);

  ControllerTargetSample target;
  target.profile = kProfileConstant;
  target.values = {7.5};
  builder.on_target(target);
  builder.on_vehicle_state(vehicle(kOriginNs + 2 * kPeriodNs, 1.0));
  row = builder.on_command(command(kOriginNs + 2 * kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->target_kmh, 7.5);

  builder.on_status(status(9.0));
  builder.on_vehicle_state(vehicle(kOriginNs + 3 * kPeriodNs, 1.0));
  row = builder.on_command(command(kOriginNs + 3 * kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->target_kmh, 9.0);
  EXPECT_EQ(builder.rows_without_target(), 1u);
}

TEST(StreamRowBuilder, AGapOfMoreThanGapPeriodsRestartsTheDifferences) {
  StreamRowBuilder builder(options(kPeriodS, 0.5, 2.0));
  builder.on_joint_state(joint(kOriginNs, 2.0));
  builder.on_vehicle_state(vehicle(kOriginNs, 1.0));
  ASSERT_TRUE(builder.on_command(command(kOriginNs, 1.0), kOriginNs));
  builder.on_vehicle_state(vehicle(kOriginNs + 3 * kPeriodNs, 5.0));
  const auto row = builder.on_command(command(kOriginNs + 3 * kPeriodNs, 1.0), kOriginNs);
  ASSERT_TRUE(row);
  EXPECT_EQ(row->acceleration_mps2, 0.0);
  EXPECT_EQ(builder.estimator_restarts(), 1u);
}

TEST(StreamRowBuilder, RejectsOptionsOutOfRangeNamingThem) {
  try {
    StreamRowBuilder builder(options(0));
    ADD_FAILURE() << "a zero period was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("control_period_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(StreamRowBuilder(options(kPeriodS, -1)), RecorderError);
  EXPECT_THROW(StreamRowBuilder(options(kPeriodS, 0.5, 0.5)), RecorderError);
}

}  // namespace
}  // namespace ddc::dataset_recorder
