#include "ddc/core/runtime/convert.hpp"

#include <string>

namespace ddc::core {

namespace {
constexpr std::int64_t kNsPerSecond = 1'000'000'000;
}

builtin_interfaces::msg::Time to_time_msg(std::int64_t ns) {
  std::int64_t sec = ns / kNsPerSecond;
  std::int64_t rem = ns % kNsPerSecond;
  if (rem < 0) {  // nanosec is unsigned: borrow a second for times before the epoch
    rem += kNsPerSecond;
    --sec;
  }
  builtin_interfaces::msg::Time t;
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(rem));
  return t;
}

std::int64_t from_time_msg(const builtin_interfaces::msg::Time& time) {
  return static_cast<std::int64_t>(time.sec()) * kNsPerSecond + time.nanosec();
}

lifecycle_msgs::msg::State to_msg(State state) {
  lifecycle_msgs::msg::State msg;
  msg.id(static_cast<std::uint8_t>(state));
  msg.label(std::string(label(state)));
  return msg;
}

lifecycle_msgs::msg::Transition transition_msg(std::uint8_t id) {
  lifecycle_msgs::msg::Transition msg;
  msg.id(id);
  msg.label(std::string(transition_label(id)));
  return msg;
}

rcl_interfaces::msg::ParameterValue to_msg(const ParameterValue& value) {
  rcl_interfaces::msg::ParameterValue msg;
  msg.type(static_cast<std::uint8_t>(type_of(value)));
  std::visit(
      [&msg](const auto& v) {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, bool>) msg.bool_value(v);
        else if constexpr (std::is_same_v<V, std::int64_t>) msg.integer_value(v);
        else if constexpr (std::is_same_v<V, double>) msg.double_value(v);
        else if constexpr (std::is_same_v<V, std::string>) msg.string_value(v);
        else if constexpr (std::is_same_v<V, std::vector<bool>>) msg.bool_array_value(v);
        else if constexpr (std::is_same_v<V, std::vector<std::int64_t>>) {
          msg.integer_array_value(std::vector<int64_t>(v.begin(), v.end()));
        } else if constexpr (std::is_same_v<V, std::vector<double>>) msg.double_array_value(v);
        else if constexpr (std::is_same_v<V, std::vector<std::string>>) msg.string_array_value(v);
      },
      value);
  return msg;
}

ParameterValue from_msg(const rcl_interfaces::msg::ParameterValue& msg) {
  switch (static_cast<ParameterType>(msg.type())) {
    case ParameterType::NotSet: return std::monostate{};
    case ParameterType::Bool: return msg.bool_value();
    case ParameterType::Integer: return static_cast<std::int64_t>(msg.integer_value());
    case ParameterType::Double: return msg.double_value();
    case ParameterType::String: return msg.string_value();
    case ParameterType::BoolArray: return msg.bool_array_value();
    case ParameterType::IntegerArray:
      return std::vector<std::int64_t>(msg.integer_array_value().begin(), msg.integer_array_value().end());
    case ParameterType::DoubleArray: return msg.double_array_value();
    case ParameterType::StringArray: return msg.string_array_value();
    case ParameterType::ByteArray: break;
  }
  throw ParameterError("parameter type id " + std::to_string(msg.type()) + " is not supported");
}

rcl_interfaces::msg::Parameter to_msg(const Parameter& parameter) {
  rcl_interfaces::msg::Parameter msg;
  msg.name(parameter.name);
  msg.value(to_msg(parameter.value));
  return msg;
}

rcl_interfaces::msg::ParameterDescriptor to_msg(const ParameterDescriptor& d) {
  rcl_interfaces::msg::ParameterDescriptor msg;
  msg.name(d.name);
  msg.type(static_cast<std::uint8_t>(d.type));
  msg.description(d.description);
  msg.additional_constraints(d.additional_constraints);
  msg.read_only(d.read_only);
  msg.dynamic_typing(false);
  if (d.floating_point_range) {
    rcl_interfaces::msg::FloatingPointRange r;
    r.from_value(d.floating_point_range->from);
    r.to_value(d.floating_point_range->to);
    r.step(d.floating_point_range->step);
    msg.floating_point_range().push_back(r);
  }
  if (d.integer_range) {
    rcl_interfaces::msg::IntegerRange r;
    r.from_value(d.integer_range->from);
    r.to_value(d.integer_range->to);
    r.step(static_cast<std::uint64_t>(d.integer_range->step));
    msg.integer_range().push_back(r);
  }
  return msg;
}

ParameterDescriptor from_msg(const rcl_interfaces::msg::ParameterDescriptor& msg) {
  ParameterDescriptor d;
  d.name = msg.name();
  d.type = static_cast<ParameterType>(msg.type());
  d.description = msg.description();
  d.additional_constraints = msg.additional_constraints();
  d.read_only = msg.read_only();
  if (!msg.floating_point_range().empty()) {
    const auto& r = msg.floating_point_range().front();
    d.floating_point_range = FloatingPointRange{r.from_value(), r.to_value(), r.step()};
  }
  if (!msg.integer_range().empty()) {
    const auto& r = msg.integer_range().front();
    d.integer_range = IntegerRange{r.from_value(), r.to_value(), static_cast<std::int64_t>(r.step())};
  }
  return d;
}

}  // namespace ddc::core
