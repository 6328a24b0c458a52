#include "ddc/can/dbc.hpp"

#include <cmath>

namespace ddc::can {
namespace {

std::uint64_t id_key(std::uint32_t id, bool extended) {
  return (static_cast<std::uint64_t>(extended) << 32) | id;
}

}  // namespace

const Signal* Message::find_signal(std::string_view signal_name) const {
  for (const Signal& s : signals) {
    if (s.name == signal_name) return &s;
  }
  return nullptr;
}

const Signal* Message::multiplexor() const {
  for (const Signal& s : signals) {
    if (s.is_multiplexor && !s.multiplexer_value) return &s;
  }
  return nullptr;
}

void DbcDatabase::build_index() {
  by_id_.clear();
  by_name_.clear();
  for (std::size_t i = 0; i < messages.size(); ++i) {
    by_id_.emplace(id_key(messages[i].id, messages[i].extended), i);
    by_name_.emplace(messages[i].name, i);
  }
}

const Message* DbcDatabase::find_message(std::uint32_t id, bool extended) const {
  const auto it = by_id_.find(id_key(id, extended));
  return it == by_id_.end() ? nullptr : &messages[it->second];
}

const Message* DbcDatabase::find_message(std::string_view name) const {
  const auto it = by_name_.find(std::string(name));
  return it == by_name_.end() ? nullptr : &messages[it->second];
}

const Node* DbcDatabase::find_node(std::string_view name) const {
  for (const Node& n : nodes) {
    if (n.name == name) return &n;
  }
  return nullptr;
}

const AttributeDefinition* DbcDatabase::find_attribute_definition(std::string_view name) const {
  for (const AttributeDefinition& d : attribute_definitions) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

std::optional<double> DbcDatabase::cycle_time_ms(const Message& message) const {
  const auto v = attribute(message.attributes, "GenMsgCycleTime");
  if (!v) return std::nullopt;
  double ms = 0;
  if (const auto* i = std::get_if<std::int64_t>(&*v)) ms = static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&*v)) ms = *d;
  if (!(ms > 0) || !std::isfinite(ms)) return std::nullopt;
  return ms;
}

std::optional<AttributeValue> DbcDatabase::attribute(const AttributeMap& object,
                                                     std::string_view name) const {
  const AttributeDefinition* def = find_attribute_definition(name);
  std::optional<AttributeValue> value;
  if (const auto it = object.find(name); it != object.end()) {
    value = it->second;
  } else if (def != nullptr) {
    value = def->default_value;
  }
  if (value && def != nullptr && def->type == AttributeType::kEnum) {
    if (const auto* index = std::get_if<std::int64_t>(&*value);
        index != nullptr && *index >= 0 && static_cast<std::size_t>(*index) < def->enum_values.size()) {
      return AttributeValue{def->enum_values[static_cast<std::size_t>(*index)]};
    }
  }
  return value;
}

}  // namespace ddc::can
