#include "ddc/core/parameters.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <limits>
#include <utility>

namespace ddc::core {

// --- values -----------------------------------------------------------------------------

ParameterType type_of(const ParameterValue& value) {
  return std::visit(
      [](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return ParameterType::NotSet;
        } else {
          return detail::parameter_type_of<T>();
        }
      },
      value);
}

std::string_view type_name(ParameterType type) {
  switch (type) {
    case ParameterType::NotSet: return "not set";
    case ParameterType::Bool: return "bool";
    case ParameterType::Integer: return "integer";
    case ParameterType::Double: return "double";
    case ParameterType::String: return "string";
    case ParameterType::ByteArray: return "byte array";
    case ParameterType::BoolArray: return "bool array";
    case ParameterType::IntegerArray: return "integer array";
    case ParameterType::DoubleArray: return "double array";
    case ParameterType::StringArray: return "string array";
  }
  return "unknown type";
}

namespace {

std::string double_text(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, result.ptr);
  // Keep it a double when read back as YAML: "1" would come back as an integer.
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  out += '"';
  return out;
}

template <class T>
std::string element_text(const T& element) {
  if constexpr (std::is_same_v<T, bool>) {
    return element ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return std::to_string(element);
  } else if constexpr (std::is_same_v<T, double>) {
    return double_text(element);
  } else {
    return quoted(element);
  }
}

/// The value as it appears in messages: strings quoted so that "" and " " are visible.
std::string value_text(const ParameterValue& value) {
  if (const auto* text = std::get_if<std::string>(&value)) return quoted(*text);
  return to_string(value);
}

bool is_array(ParameterType type) {
  return type == ParameterType::BoolArray || type == ParameterType::IntegerArray ||
         type == ParameterType::DoubleArray || type == ParameterType::StringArray;
}

bool is_empty_array(const ParameterValue& value) {
  return std::visit(
      [](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate> || std::is_same_v<T, bool> ||
                      std::is_same_v<T, std::int64_t> || std::is_same_v<T, double> ||
                      std::is_same_v<T, std::string>) {
          return false;
        } else {
          return v.empty();
        }
      },
      value);
}

ParameterValue empty_array_of(ParameterType type) {
  switch (type) {
    case ParameterType::BoolArray: return std::vector<bool>{};
    case ParameterType::IntegerArray: return std::vector<std::int64_t>{};
    case ParameterType::DoubleArray: return std::vector<double>{};
    default: return std::vector<std::string>{};
  }
}

/// ROS 2 (rclcpp) comparison for range bounds and steps: within 100 ulp, relative.
bool nearly_equal(double x, double y) {
  constexpr double kUlp = 100;
  return std::abs(x - y) <= std::numeric_limits<double>::epsilon() * std::abs(x + y) * kUlp;
}

std::string range_text(const IntegerRange& range) {
  std::string text = "[" + std::to_string(range.from) + ", " + std::to_string(range.to) + "]";
  if (range.step != 0) text += " in steps of " + std::to_string(range.step);
  return text;
}

std::string range_text(const FloatingPointRange& range) {
  std::string text = "[" + double_text(range.from) + ", " + double_text(range.to) + "]";
  if (range.step != 0) text += " in steps of " + double_text(range.step);
  return text;
}

bool in_range(std::int64_t value, const IntegerRange& range) {
  if (value == range.from || value == range.to) return true;
  if (value < range.from || value > range.to) return false;
  return range.step == 0 || (value - range.from) % range.step == 0;
}

bool in_range(double value, const FloatingPointRange& range) {
  if (std::isnan(value)) return false;
  if (nearly_equal(value, range.from) || nearly_equal(value, range.to)) return true;
  if (value < range.from || value > range.to) return false;
  if (range.step == 0) return true;
  const double steps = std::round((value - range.from) / range.step);
  return nearly_equal(value, range.from + steps * range.step);
}

/// Checks every element (or the scalar) of @p values; fills @p error for the first outside.
template <class T, class Range>
bool check_range(const std::string& name, const std::vector<T>& values, bool scalar, const Range& range,
                 std::string& error) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (in_range(values[i], range)) continue;
    error = name + (scalar ? "" : "[" + std::to_string(i) + "]") + " = " + element_text(values[i]) +
            ": must be in " + range_text(range);
    return false;
  }
  return true;
}

std::string check_descriptor(const ParameterDescriptor& d) {
  const std::string& n = d.name;
  if (n.empty()) return "parameter name is empty";
  if (d.type == ParameterType::NotSet) return n + ": needs a type or a default value";
  if (d.type == ParameterType::ByteArray) return n + ": byte array parameters are not supported";
  if (d.integer_range && d.floating_point_range)
    return n + ": has both an integer and a floating-point range";
  if (const auto& r = d.integer_range) {
    if (d.type != ParameterType::Integer && d.type != ParameterType::IntegerArray) {
      return n + ": an integer range needs an integer type, not " + std::string(type_name(d.type));
    }
    if (r->from > r->to || r->step < 0) return n + ": invalid integer range " + range_text(*r);
  }
  if (const auto& r = d.floating_point_range) {
    if (d.type != ParameterType::Double && d.type != ParameterType::DoubleArray) {
      return n + ": a floating-point range needs a double type, not " + std::string(type_name(d.type));
    }
    if (!std::isfinite(r->from) || !std::isfinite(r->to) || !std::isfinite(r->step) || r->from > r->to ||
        r->step < 0) {
      return n + ": invalid floating-point range " + range_text(*r);
    }
  }
  return {};
}

}  // namespace

std::string to_string(const ParameterValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return "not set";
        } else if constexpr (std::is_same_v<T, std::string>) {
          return v;
        } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::int64_t> ||
                             std::is_same_v<T, double>) {
          return element_text(v);
        } else {
          std::string text = "[";
          for (std::size_t i = 0; i < v.size(); ++i) {
            if (i > 0) text += ", ";
            text += element_text(static_cast<typename T::value_type>(v[i]));
          }
          return text + "]";
        }
      },
      value);
}

namespace detail {
void throw_type_mismatch(std::string_view name, ParameterType wanted, const ParameterValue& value) {
  throw ParameterError(std::string(name) + ": expected " + std::string(type_name(wanted)) + ", got " +
                       std::string(type_name(type_of(value))) + " " + value_text(value));
}
}  // namespace detail

// --- callback handles -------------------------------------------------------------------

struct CallbackHandle::Registry {
  // Recursive: a callback may drop its own handle while set() is calling it. Held by set()
  // while callbacks run, so once reset() returns the callback is never called again.
  std::recursive_mutex mutex;
  std::vector<std::pair<std::uint64_t, ParameterStore::SetCallback>> callbacks;
  std::uint64_t next_id = 1;
};

CallbackHandle::CallbackHandle(std::weak_ptr<Registry> registry, std::uint64_t id)
    : registry_(std::move(registry)), id_(id) {}

CallbackHandle::CallbackHandle(CallbackHandle&& other) noexcept
    : registry_(std::move(other.registry_)), id_(std::exchange(other.id_, 0)) {}

CallbackHandle& CallbackHandle::operator=(CallbackHandle&& other) noexcept {
  if (this != &other) {
    reset();
    registry_ = std::move(other.registry_);
    id_ = std::exchange(other.id_, 0);
  }
  return *this;
}

CallbackHandle::~CallbackHandle() {
  reset();
}

void CallbackHandle::reset() {
  if (const auto registry = registry_.lock()) {
    std::lock_guard lock(registry->mutex);
    std::erase_if(registry->callbacks, [this](const auto& entry) { return entry.first == id_; });
  }
  registry_.reset();
  id_ = 0;
}

// --- store ------------------------------------------------------------------------------

namespace {
/// Marks the calling thread as the writer for the duration of a declare/set.
class WriterScope {
 public:
  explicit WriterScope(std::atomic<std::thread::id>& writer) : writer_(writer) {
    writer_.store(std::this_thread::get_id());
  }
  WriterScope(const WriterScope&) = delete;
  WriterScope& operator=(const WriterScope&) = delete;
  ~WriterScope() { writer_.store(std::thread::id{}); }

 private:
  std::atomic<std::thread::id>& writer_;
};

constexpr std::string_view kReentrantSet =
    "parameters cannot be set or declared from within a parameter callback or event listener";
}  // namespace

ParameterStore::ParameterStore(std::string node_name)
    : node_name_(std::move(node_name)), callbacks_(std::make_shared<CallbackHandle::Registry>()) {}

ParameterStore::~ParameterStore() = default;

void ParameterStore::set_overrides(std::vector<ParameterOverride> overrides) {
  if (writer_.load() == std::this_thread::get_id()) throw ParameterError(std::string(kReentrantSet));
  std::lock_guard write_lock(write_mutex_);
  std::lock_guard lock(mutex_);
  overrides_ = std::move(overrides);
  override_used_.assign(overrides_.size(), false);
}

ParameterValue ParameterStore::validate(const ParameterDescriptor& descriptor, const ParameterValue& value,
                                        std::string& error) {
  const std::string& name = descriptor.name;
  const ParameterType wanted = descriptor.type;
  const ParameterType actual = type_of(value);
  ParameterValue stored = value;
  if (actual == ParameterType::NotSet) {
    error = name + ": a declared parameter cannot be unset";
    return {};
  }
  if (actual != wanted) {
    if (wanted == ParameterType::Double && actual == ParameterType::Integer) {
      stored = static_cast<double>(std::get<std::int64_t>(value));
    } else if (wanted == ParameterType::DoubleArray && actual == ParameterType::IntegerArray) {
      const auto& integers = std::get<std::vector<std::int64_t>>(value);
      stored = std::vector<double>(integers.begin(), integers.end());
    } else if (is_array(wanted) && is_empty_array(value)) {
      stored = empty_array_of(wanted);
    } else {
      error = name + ": expected " + std::string(type_name(wanted)) + ", got " +
              std::string(type_name(actual)) + " " + value_text(value);
      return {};
    }
  }
  bool ok = true;
  if (const auto& range = descriptor.integer_range) {
    if (const auto* scalar = std::get_if<std::int64_t>(&stored)) {
      ok = check_range(name, std::vector<std::int64_t>{*scalar}, true, *range, error);
    } else if (const auto* array = std::get_if<std::vector<std::int64_t>>(&stored)) {
      ok = check_range(name, *array, false, *range, error);
    }
  }
  if (const auto& range = descriptor.floating_point_range) {
    if (const auto* scalar = std::get_if<double>(&stored)) {
      ok = check_range(name, std::vector<double>{*scalar}, true, *range, error);
    } else if (const auto* array = std::get_if<std::vector<double>>(&stored)) {
      ok = check_range(name, *array, false, *range, error);
    }
  }
  if (!ok) return {};
  error.clear();
  return stored;
}

ParameterValue ParameterStore::declare(ParameterDescriptor descriptor, ParameterValue default_value) {
  if (writer_.load() == std::this_thread::get_id()) {
    throw ParameterError(descriptor.name + ": " + std::string(kReentrantSet));
  }
  std::lock_guard write_lock(write_mutex_);
  const WriterScope writer(writer_);
  if (descriptor.type == ParameterType::NotSet) descriptor.type = type_of(default_value);
  if (const std::string problem = check_descriptor(descriptor); !problem.empty()) {
    throw ParameterError(problem);
  }

  ParameterValue candidate = std::move(default_value);
  std::string source = "default value";
  std::optional<std::size_t> used_override;
  {
    std::lock_guard lock(mutex_);
    if (entries_.count(descriptor.name) != 0) throw ParameterError(descriptor.name + ": already declared");
    for (std::size_t i = overrides_.size(); i-- > 0;) {
      if (overrides_[i].parameter.name == descriptor.name) {
        candidate = overrides_[i].parameter.value;
        source = overrides_[i].source;
        used_override = i;
        break;
      }
    }
  }
  std::string error;
  ParameterValue value = validate(descriptor, candidate, error);
  if (!error.empty()) throw ParameterError(error + " (" + source + ")");
  // As rclcpp does, the on-set callbacks vet declarations too.
  if (const SetResult verdict = ask_callbacks({{descriptor.name, value}}); !verdict.successful) {
    throw ParameterError(verdict.reason + " (" + source + ")");
  }

  const std::string name = descriptor.name;
  {
    std::lock_guard lock(mutex_);
    // Every matching override was consulted (the last one won), so none of them is unused.
    if (used_override) {
      for (std::size_t i = 0; i < overrides_.size(); ++i) {
        if (overrides_[i].parameter.name == name) override_used_[i] = true;
      }
    }
    entries_.emplace(name, Entry{std::move(descriptor), value});
  }
  ParameterEvent event;
  event.node = node_name_;
  event.new_parameters.push_back({name, value});
  emit(event);
  return value;
}

bool ParameterStore::has(std::string_view name) const {
  std::lock_guard lock(mutex_);
  return entries_.find(name) != entries_.end();
}

ParameterValue ParameterStore::get(std::string_view name) const {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(name);
  if (it == entries_.end()) throw ParameterError(std::string(name) + ": no such parameter");
  return it->second.value;
}

SetResult ParameterStore::set(const std::vector<Parameter>& parameters) {
  if (writer_.load() == std::this_thread::get_id()) return {false, std::string(kReentrantSet)};
  std::lock_guard write_lock(write_mutex_);
  const WriterScope writer(writer_);
  return apply_set(parameters);
}

SetResult ParameterStore::apply_set(const std::vector<Parameter>& parameters) {
  if (parameters.empty()) return {true, {}};
  std::vector<Parameter> accepted;
  accepted.reserve(parameters.size());
  {
    std::lock_guard lock(mutex_);
    for (const Parameter& parameter : parameters) {
      const auto it = entries_.find(parameter.name);
      if (it == entries_.end()) return {false, parameter.name + ": no such parameter"};
      const ParameterDescriptor& descriptor = it->second.descriptor;
      if (descriptor.read_only) return {false, parameter.name + ": read-only"};
      std::string error;
      ParameterValue value = validate(descriptor, parameter.value, error);
      if (!error.empty()) return {false, error};
      accepted.push_back({parameter.name, std::move(value)});
    }
  }
  if (SetResult verdict = ask_callbacks(accepted); !verdict.successful) return verdict;
  {
    std::lock_guard lock(mutex_);
    for (const Parameter& parameter : accepted) entries_.find(parameter.name)->second.value = parameter.value;
  }
  ParameterEvent event;
  event.node = node_name_;
  event.changed_parameters = std::move(accepted);
  emit(event);
  return {true, {}};
}

SetResult ParameterStore::ask_callbacks(const std::vector<Parameter>& parameters) {
  std::lock_guard lock(callbacks_->mutex);
  // Copy: a callback may reset its own handle, which edits the list.
  const auto callbacks = callbacks_->callbacks;
  for (const auto& [id, callback] : callbacks) {
    SetResult verdict;
    try {
      verdict = callback(parameters);
    } catch (const std::exception& e) {
      verdict = {false, e.what()};
    }
    if (!verdict.successful) {
      if (verdict.reason.empty()) verdict.reason = "rejected by a parameter callback";
      return verdict;
    }
  }
  return {true, {}};
}

std::vector<SetResult> ParameterStore::set_individually(const std::vector<Parameter>& parameters) {
  std::vector<SetResult> results;
  results.reserve(parameters.size());
  for (const Parameter& parameter : parameters) results.push_back(set({parameter}));
  return results;
}

CallbackHandle ParameterStore::add_on_set_callback(SetCallback callback) {
  std::lock_guard lock(callbacks_->mutex);
  const std::uint64_t id = callbacks_->next_id++;
  callbacks_->callbacks.emplace_back(id, std::move(callback));
  return CallbackHandle(callbacks_, id);
}

void ParameterStore::on_event(EventListener listener) {
  std::lock_guard lock(listeners_mutex_);
  listeners_.push_back(std::move(listener));
}

void ParameterStore::emit(const ParameterEvent& event) {
  std::vector<EventListener> listeners;
  {
    std::lock_guard lock(listeners_mutex_);
    listeners = listeners_;
  }
  for (const auto& listener : listeners) {
    try {
      listener(event);
    } catch (...) {
      // Notification is best effort: the change is already stored and must be reported as done.
    }
  }
}

std::vector<std::string> ParameterStore::list(std::string_view prefix) const {
  if (!prefix.empty() && prefix.back() == '.') prefix.remove_suffix(1);
  std::lock_guard lock(mutex_);
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) {
    const std::string_view n = name;
    if (prefix.empty() || n == prefix ||
        (n.size() > prefix.size() && n.substr(0, prefix.size()) == prefix && n[prefix.size()] == '.')) {
      names.push_back(name);
    }
  }
  return names;
}

std::vector<ParameterDescriptor> ParameterStore::describe(const std::vector<std::string>& names) const {
  std::lock_guard lock(mutex_);
  std::vector<ParameterDescriptor> descriptors;
  descriptors.reserve(names.size());
  for (const std::string& name : names) {
    const auto it = entries_.find(name);
    if (it == entries_.end()) throw ParameterError(name + ": no such parameter");
    descriptors.push_back(it->second.descriptor);
  }
  return descriptors;
}

std::vector<ParameterOverride> ParameterStore::unused_overrides() const {
  std::lock_guard lock(mutex_);
  std::vector<ParameterOverride> unused;
  for (std::size_t i = 0; i < overrides_.size(); ++i) {
    if (!override_used_[i]) unused.push_back(overrides_[i]);
  }
  return unused;
}

}  // namespace ddc::core
