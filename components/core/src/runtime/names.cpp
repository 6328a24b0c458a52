#include "ddc/core/runtime/names.hpp"

#include <algorithm>
#include <cctype>
#include <optional>

namespace ddc::core {

namespace {

bool is_segment_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_segment_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

/// Checks "a/b_c/d1": non-empty segments of [A-Za-z0-9_], each starting with a letter or '_'.
void validate_segments(std::string_view name, std::string_view original, std::string_view what) {
  if (name.empty()) throw NameError(std::string(what) + " '" + std::string(original) + "' is empty");
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find('/', start), name.size());
    const std::string_view segment = name.substr(start, end - start);
    if (segment.empty()) {
      throw NameError(std::string(what) + " '" + std::string(original) + "' has an empty segment");
    }
    if (!is_segment_start(segment.front())) {
      throw NameError(std::string(what) + " '" + std::string(original) +
                      "': each segment must start with a letter or '_'");
    }
    for (const char c : segment) {
      if (!is_segment_char(c)) {
        throw NameError(std::string(what) + " '" + std::string(original) + "': character '" +
                        std::string(1, c) + "' is not allowed (use [A-Za-z0-9_/])");
      }
    }
    start = end + 1;
  }
}

}  // namespace

void validate_node_name(std::string_view name) { validate_segments(name, name, "node name"); }

std::string resolve_name(std::string_view name, std::string_view node_name) {
  std::string resolved;
  if (name.starts_with("~/")) {
    resolved = std::string(node_name) + "/" + std::string(name.substr(2));
  } else if (name.starts_with('/')) {
    resolved = std::string(name.substr(1));
  } else {
    resolved = std::string(name);
  }
  validate_segments(resolved, name, "name");
  return resolved;
}

std::string dds_topic_name(std::string_view resolved) { return "rt/" + std::string(resolved); }
std::string dds_request_topic(std::string_view resolved_service) {
  return "rq/" + std::string(resolved_service) + "Request";
}
std::string dds_reply_topic(std::string_view resolved_service) {
  return "rr/" + std::string(resolved_service) + "Reply";
}

RosName ros_name_of(std::string_view dds_topic) {
  auto strip = [&](std::string_view prefix, std::string_view suffix) -> std::optional<std::string> {
    if (dds_topic.size() > prefix.size() + suffix.size() && dds_topic.starts_with(prefix) &&
        dds_topic.ends_with(suffix)) {
      return std::string(dds_topic.substr(prefix.size(), dds_topic.size() - prefix.size() - suffix.size()));
    }
    return std::nullopt;
  };
  if (auto n = strip("rt/", "")) return {TopicKind::Topic, *n};
  if (auto n = strip("rq/", "Request")) return {TopicKind::Request, *n};
  if (auto n = strip("rr/", "Reply")) return {TopicKind::Reply, *n};
  return {TopicKind::Other, std::string(dds_topic)};
}

}  // namespace ddc::core
