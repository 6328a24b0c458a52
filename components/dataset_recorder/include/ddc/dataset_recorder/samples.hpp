#pragma once
/// @file
/// The recorded topics as plain structs (the node converts the DDS messages), and their
/// per-topic CSV format.
///
/// Every per-topic CSV starts with `receive_time_ns,sample_time_ns`: the recorder's node time
/// when the sample arrived and the sample's own stamp, both ns (since the Unix epoch, or sim
/// time under use_sim_time). Then the message's fields in IDL order, with these conventions:
/// - arrays (names, positions, predicted speeds, profile values) are one field with the
///   elements joined by ';' (empty field = empty array), in the message's order, so
///   `names` and each value array of the same row line up element by element;
/// - doubles in the shortest text that reads back to the same value (std::to_chars);
///   booleans 1/0;
/// - strings (names, mode) with any ',', ';', '\r' or '\n' replaced by '_', so that no field
///   ever needs quoting and every line has exactly the header's number of fields.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace ddc::dataset_recorder {

/// `vehicle/state`.
struct VehicleStateSample {
  std::int64_t stamp_ns = 0;
  double speed_kmh = 0;
  double accel_mps2 = 0;
  double accel_pedal = 0;  ///< 0..1
  double motor_torque_nm = 0;
  bool valid = false;
  std::uint32_t age_ms = 0;
};

/// `musashi/joint_state`.
struct JointStateSample {
  std::int64_t stamp_ns = 0;
  std::vector<std::string> names;
  std::vector<double> position_deg;
  std::vector<double> velocity_dps;
  std::vector<double> position_from_muscles_deg;
};

/// `musashi/joint_command`.
struct JointCommandSample {
  std::int64_t stamp_ns = 0;
  std::vector<std::string> names;
  std::vector<double> position_deg;
};

/// `controller/target` (profile ids as ddc_msgs::msg::ControllerTarget_Constants).
struct ControllerTargetSample {
  std::int64_t stamp_ns = 0;
  std::uint8_t profile = 0;
  std::vector<double> values;
};
inline constexpr std::uint8_t kProfileConstant = 0;  ///< values = [speed_kmh]

/// `controller/status`.
struct ControllerStatusSample {
  std::int64_t stamp_ns = 0;
  std::string mode;
  double target_kmh = 0;
  double speed_kmh = 0;
  double command_deg = 0;
  std::vector<double> predicted_kmh;
  double loss = 0;
  double solve_time_us = 0;
  // Issue 12: the ensemble's spread and the trust gate (ControllerStatus; 0 = off/none).
  double spread_kmh = 0;
  double residual_kmh = 0;
  double uncertainty_kmh = 0;
  std::uint8_t trust_gate = 0;  ///< ddc_msgs::msg::ControllerStatus_Constants::TRUST_*
  double fallback_weight = 0;
};

/// The recorded topics, in the order of kTopics.
enum class Topic : std::uint8_t { kVehicleState, kJointState, kJointCommand, kControllerTarget, kControllerStatus };
inline constexpr std::size_t kTopicCount = 5;

struct TopicInfo {
  std::string_view topic;   ///< the ROS name, e.g. "vehicle/state"
  std::string_view file;    ///< the CSV in the session directory
  std::string_view header;  ///< its header line
};

inline constexpr std::array<TopicInfo, kTopicCount> kTopics = {{
    {"vehicle/state", "vehicle_state.csv",
     "receive_time_ns,sample_time_ns,speed_kmh,accel_mps2,accel_pedal,motor_torque_nm,valid,age_ms"},
    {"musashi/joint_state", "joint_state.csv",
     "receive_time_ns,sample_time_ns,names,position_deg,velocity_dps,position_from_muscles_deg"},
    {"musashi/joint_command", "joint_command.csv", "receive_time_ns,sample_time_ns,names,position_deg"},
    {"controller/target", "controller_target.csv", "receive_time_ns,sample_time_ns,profile,values"},
    {"controller/status", "controller_status.csv",
     "receive_time_ns,sample_time_ns,mode,target_kmh,speed_kmh,command_deg,predicted_kmh,loss,solve_time_us,"
     "spread_kmh,residual_kmh,uncertainty_kmh,trust_gate,fallback_weight"},
}};

inline const TopicInfo& topic_info(Topic topic) { return kTopics[static_cast<std::size_t>(topic)]; }

/// One CSV line (without '\n') per sample, as the file comment above describes.
std::string csv_line(std::int64_t receive_ns, const VehicleStateSample& s);
std::string csv_line(std::int64_t receive_ns, const JointStateSample& s);
std::string csv_line(std::int64_t receive_ns, const JointCommandSample& s);
std::string csv_line(std::int64_t receive_ns, const ControllerTargetSample& s);
std::string csv_line(std::int64_t receive_ns, const ControllerStatusSample& s);

/// The shortest text that reads back to @p value ("nan"/"inf" for non-finite values).
std::string format_double(double value);

}  // namespace ddc::dataset_recorder
