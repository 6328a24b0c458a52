#include "ddc/dataset_recorder/stream_row_builder.hpp"

#include <cmath>
#include <string>

#include "ddc/dataset_recorder/files.hpp"

namespace ddc::dataset_recorder {

StreamRowBuilder::StreamRowBuilder(StreamBuilderOptions options) : options_(options) {
  if (!(options_.control_period_s > 0) || !std::isfinite(options_.control_period_s)) {
    throw RecorderError("control_period_s = " + format_double(options_.control_period_s) + ": must be > 0");
  }
  if (!(options_.max_state_age_s > 0) || !std::isfinite(options_.max_state_age_s)) {
    throw RecorderError("max_state_age_s = " + format_double(options_.max_state_age_s) + ": must be > 0");
  }
  if (!(options_.gap_periods >= 1) || !std::isfinite(options_.gap_periods)) {
    throw RecorderError("gap_periods = " + format_double(options_.gap_periods) + ": must be >= 1");
  }
}

void StreamRowBuilder::on_joint_state(const JointStateSample& s) {
  if (!s.position_deg.empty() && std::isfinite(s.position_deg[0])) {
    joint_angle_deg_ = s.position_deg[0];
  } else {
    joint_angle_deg_.reset();
  }
}

void StreamRowBuilder::on_target(const ControllerTargetSample& s) {
  if (s.profile == kProfileConstant && !s.values.empty() && std::isfinite(s.values[0])) {
    constant_target_kmh_ = s.values[0];
  }
}

std::optional<ddcnet::StreamRow> StreamRowBuilder::skip(std::uint64_t& counter) {
  ++counter;
  restart_differences_ = true;  // the next row's differences would span the skipped tick
  return std::nullopt;
}

std::optional<ddcnet::StreamRow> StreamRowBuilder::on_command(const JointCommandSample& command,
                                                              std::int64_t origin_ns) {
  if (command.position_deg.empty() || !std::isfinite(command.position_deg[0])) return skip(skips_.empty_command);
  if (!vehicle_) return skip(skips_.no_vehicle_state);
  if (!vehicle_->valid || !std::isfinite(vehicle_->speed_kmh)) return skip(skips_.invalid_vehicle_state);
  const double age_s = static_cast<double>(command.stamp_ns - vehicle_->stamp_ns) * 1e-9;
  if (age_s > options_.max_state_age_s) return skip(skips_.stale_vehicle_state);
  if (!joint_angle_deg_) return skip(skips_.no_joint_state);
  const double time_s = static_cast<double>(command.stamp_ns - origin_ns) * 1e-9;
  if (last_time_s_ && !(time_s > *last_time_s_)) {
    ++skips_.time_not_increasing;  // a duplicate or reordered command: the previous row stands
    return std::nullopt;
  }
  const bool gap = last_time_s_ && time_s - *last_time_s_ > options_.gap_periods * options_.control_period_s;
  if (restart_differences_ || gap) {
    if (rows_ > 0) ++estimator_restarts_;
    estimator_.reset();
    restart_differences_ = false;
  }
  const control::ControlState state =
      estimator_.update(vehicle_->speed_kmh, *joint_angle_deg_, options_.control_period_s);

  ddcnet::StreamRow row;
  row.time_s = time_s;
  row.velocity_kmh = state.speed_kmh;
  row.acceleration_mps2 = state.accel_mps2;
  row.joint_angle_deg = state.ankle_deg;
  row.joint_velocity_dps = state.ankle_vel_dps;
  row.command_deg = command.position_deg[0];
  if (status_target_kmh_ && std::isfinite(*status_target_kmh_)) {
    row.target_kmh = *status_target_kmh_;
  } else if (constant_target_kmh_) {
    row.target_kmh = *constant_target_kmh_;
  } else {
    row.target_kmh = 0;
    ++rows_without_target_;
  }
  last_time_s_ = time_s;
  ++rows_;
  return row;
}

void StreamRowBuilder::restart() {
  estimator_.reset();
  restart_differences_ = true;
  last_time_s_.reset();
  skips_ = {};
  rows_ = 0;
  rows_without_target_ = 0;
  estimator_restarts_ = 0;
}

}  // namespace ddc::dataset_recorder
