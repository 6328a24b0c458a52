#pragma once
/// @file
/// Every IDL struct of ddc_types, by its registered DDS type name, so tools (ddcctl topic echo)
/// can subscribe to and print a topic whose type they only learn from discovery.

#include <span>
#include <string_view>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include "ddc/types/yaml_writer.hpp"

namespace ddc::types {

struct TypeInfo {
  std::string_view dds_name;  ///< as registered with -typeros2, e.g. "ddc_msgs::msg::dds_::VehicleState_"
  std::string_view ros_name;  ///< e.g. "ddc_msgs/msg/VehicleState"
  /// A new PubSubType (owned by the caller, usually handed to a TypeSupport).
  eprosima::fastdds::dds::TopicDataType* (*make_type)();
  /// Prints a sample created by that PubSubType's createData().
  void (*write_yaml)(YamlWriter& out, const void* sample);
};

std::span<const TypeInfo> registered_types();

/// The entry whose DDS or ROS name is `name`, or nullptr.
const TypeInfo* find_type(std::string_view name);

}  // namespace ddc::types
