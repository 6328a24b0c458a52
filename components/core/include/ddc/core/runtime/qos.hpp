#pragma once
/// @file
/// The QoS profiles of DESIGN §3 as named constants. config/dds/qos_profiles.xml holds the same
/// profiles for XML-configured DDS applications; a test checks that the two agree.

#include <cstdint>
#include <string_view>

namespace ddc::core {

enum class Reliability : std::uint8_t { BestEffort, Reliable };
enum class Durability : std::uint8_t { Volatile, TransientLocal };

/// A writer/reader QoS as the runtime uses it: always KEEP_LAST of `depth` samples.
struct QosProfile {
  std::string_view name;  ///< the XML profile name
  Reliability reliability = Reliability::Reliable;
  Durability durability = Durability::Volatile;
  std::int32_t depth = 10;

  constexpr QosProfile with_depth(std::int32_t new_depth) const {
    QosProfile copy = *this;
    copy.depth = new_depth;
    return copy;
  }
};

namespace qos {
/// High-rate streams (vehicle/state, joint_state, muscle_state): a lost sample is replaced by the
/// next one, so never retransmit.
inline constexpr QosProfile kSensor{"sensor", Reliability::BestEffort, Durability::Volatile, 5};
/// Commands and status (joint_command, muscle_command, controller/*, counter).
inline constexpr QosProfile kCommand{"command", Reliability::Reliable, Durability::Volatile, 10};
/// Events (transition_event, parameter_events, diagnostics): reliable, deep enough for bursts.
inline constexpr QosProfile kEvent{"event", Reliability::Reliable, Durability::Volatile, 100};
/// Service requests and replies.
inline constexpr QosProfile kService{"service", Reliability::Reliable, Durability::Volatile, 100};
/// Late-joining state (trainer/model): the newest sample reaches readers that start later.
inline constexpr QosProfile kLatched{"latched", Reliability::Reliable, Durability::TransientLocal, 1};
/// `clock`: only the newest time matters (as rclcpp's ClockQoS).
inline constexpr QosProfile kClock{"clock", Reliability::BestEffort, Durability::Volatile, 1};
}  // namespace qos

}  // namespace ddc::core
