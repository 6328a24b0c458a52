#pragma once
/// @file
/// The recorded topics' DDS messages → the recorder's samples (samples.hpp). Shared by the node
/// (live samples) and stream_from_mcap (samples read back from session.mcap), so both build the
/// same stream rows.

#include <cstdint>

#include "ddc/dataset_recorder/samples.hpp"
#include "ddc_types/introspection_generated.hpp"

namespace ddc::dataset_recorder {

inline std::int64_t stamp_ns(const builtin_interfaces::msg::Time& t) {
  return static_cast<std::int64_t>(t.sec()) * 1'000'000'000 + t.nanosec();
}
inline VehicleStateSample from_msg(const ddc_msgs::msg::VehicleState& m) {
  return {stamp_ns(m.stamp()), m.speed_kmh(), m.accel_mps2(), m.accel_pedal(), m.motor_torque_nm(),
          m.valid(), m.age_ms()};
}
inline JointStateSample from_msg(const ddc_msgs::msg::JointState& m) {
  return {stamp_ns(m.stamp()), m.names(), m.position_deg(), m.velocity_dps(), m.position_from_muscles_deg()};
}
inline JointCommandSample from_msg(const ddc_msgs::msg::JointCommand& m) {
  return {stamp_ns(m.stamp()), m.names(), m.position_deg()};
}
inline ControllerTargetSample from_msg(const ddc_msgs::msg::ControllerTarget& m) {
  return {stamp_ns(m.stamp()), m.profile(), m.values()};
}
inline ControllerStatusSample from_msg(const ddc_msgs::msg::ControllerStatus& m) {
  return {stamp_ns(m.stamp()), m.mode(),         m.target_kmh(),   m.speed_kmh(),       m.command_deg(),
          m.predicted_kmh(),    m.loss(),         m.solve_time_us(), m.spread_kmh(),      m.residual_kmh(),
          m.uncertainty_kmh(),  m.trust_gate(),   m.fallback_weight()};
}

}  // namespace ddc::dataset_recorder
