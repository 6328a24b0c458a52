#pragma once
/// @file
/// ROS 2 name mangling on DDS: topic `vehicle/state` is DDS topic `rt/vehicle/state`; service
/// `<node>/get_state` uses `rq/<node>/get_stateRequest` and `rr/<node>/get_stateReply`.

#include <stdexcept>
#include <string>
#include <string_view>

namespace ddc::core {

class NameError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Checks a node name: [A-Za-z_][A-Za-z0-9_]* segments joined by '/'.
/// @throws NameError naming the bad name and rule.
void validate_node_name(std::string_view name);

/// Resolves a topic or service name as written by a node author to its ROS 2 name without the
/// leading '/': "vehicle/state" and "/vehicle/state" stay "vehicle/state"; "~/counter" becomes
/// "<node>/counter". @throws NameError for empty names, empty segments or bad characters.
std::string resolve_name(std::string_view name, std::string_view node_name);

/// "rt/<resolved>" for a resolved topic name.
std::string dds_topic_name(std::string_view resolved);
/// "rq/<resolved>Request" and "rr/<resolved>Reply" for a resolved service name.
std::string dds_request_topic(std::string_view resolved_service);
std::string dds_reply_topic(std::string_view resolved_service);

/// Inverse mapping for tools: the ROS 2 name of a DDS topic ("rt/a/b" → "a/b",
/// "rq/n/get_stateRequest" → "n/get_state"), and what kind it is.
enum class TopicKind { Topic, Request, Reply, Other };
struct RosName {
  TopicKind kind = TopicKind::Other;
  std::string name;  ///< the ROS 2 name (the DDS name itself for Other)
};
RosName ros_name_of(std::string_view dds_topic);

}  // namespace ddc::core
