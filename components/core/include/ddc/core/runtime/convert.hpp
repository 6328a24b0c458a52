#pragma once
/// @file
/// Conversions between the DDS-free ddc_core types and their IDL messages.

#include <chrono>
#include <cstdint>

#include "ddc/core/lifecycle.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc_types/introspection_generated.hpp"

namespace ddc::core {

/// ns since the clock's epoch ↔ builtin_interfaces/Time (sec, nanosec with 0 ≤ nanosec < 1e9).
builtin_interfaces::msg::Time to_time_msg(std::int64_t ns);
std::int64_t from_time_msg(const builtin_interfaces::msg::Time& time);

lifecycle_msgs::msg::State to_msg(State state);
lifecycle_msgs::msg::Transition transition_msg(std::uint8_t id);

rcl_interfaces::msg::ParameterValue to_msg(const ParameterValue& value);
/// @throws ParameterError for a byte array (not representable in ParameterValue) or an unknown type id.
ParameterValue from_msg(const rcl_interfaces::msg::ParameterValue& value);
rcl_interfaces::msg::Parameter to_msg(const Parameter& parameter);
rcl_interfaces::msg::ParameterDescriptor to_msg(const ParameterDescriptor& descriptor);
ParameterDescriptor from_msg(const rcl_interfaces::msg::ParameterDescriptor& descriptor);

}  // namespace ddc::core
