#pragma once
/// @file
/// Typed node parameters in the ROS 2 model (rcl_interfaces): declared with a descriptor and a
/// default, overridden from parameter files and the command line at declaration, then set at
/// run time in atomic batches that node callbacks may veto.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <type_traits>
#include <variant>
#include <vector>

namespace ddc::core {

/// rcl_interfaces/ParameterType ids. ByteArray exists for id compatibility only: no
/// ParameterValue holds bytes.
enum class ParameterType : std::uint8_t {
  NotSet = 0,
  Bool = 1,
  Integer = 2,
  Double = 3,
  String = 4,
  ByteArray = 5,
  BoolArray = 6,
  IntegerArray = 7,
  DoubleArray = 8,
  StringArray = 9,
};

/// A parameter value; std::monostate means "not set".
using ParameterValue =
    std::variant<std::monostate, bool, std::int64_t, double, std::string, std::vector<bool>,
                 std::vector<std::int64_t>, std::vector<double>, std::vector<std::string>>;

ParameterType type_of(const ParameterValue& value);
/// "not set", "bool", "integer", "double", "string", "byte array", "bool array", ...
std::string_view type_name(ParameterType type);
/// YAML-like text: true, 3, 0.5, abc, [1, 2], ["a", "b"]; "not set" for monostate. Doubles
/// print in the shortest form that reads back to the same value and always with a '.' or an
/// exponent, so the text parses back to a double.
std::string to_string(const ParameterValue& value);

/// Inclusive range; step 0 = any value. As in ROS 2, a value is in range when
/// from <= v <= to and (step == 0 or (v - from) is a multiple of step or v == to).
struct IntegerRange {
  std::int64_t from = 0;
  std::int64_t to = 0;
  std::int64_t step = 0;
};
/// Inclusive range; step 0 = any value; the step test has a small relative tolerance as in ROS 2.
struct FloatingPointRange {
  double from = 0;
  double to = 0;
  double step = 0;
};

/// rcl_interfaces/ParameterDescriptor. Ranges apply element-wise to arrays.
struct ParameterDescriptor {
  std::string name;
  ParameterType type = ParameterType::NotSet;  ///< NotSet at declare → taken from the default
  std::string description;
  std::string additional_constraints;
  bool read_only = false;                                  ///< settable only by overrides at declaration
  std::optional<IntegerRange> integer_range;               ///< Integer / IntegerArray only
  std::optional<FloatingPointRange> floating_point_range;  ///< Double / DoubleArray only
};

struct Parameter {
  std::string name;
  ParameterValue value;
};

/// A value from outside the code (file or command line) applied when its name is declared.
struct ParameterOverride {
  Parameter parameter;
  std::string source;  ///< where it came from: "config/x.yaml:12" or "--param"
};

/// rcl_interfaces/SetParametersResult.
struct SetResult {
  bool successful = false;
  std::string reason;  ///< "" on success
};

/// rcl_interfaces/ParameterEvent without the timestamp (the runtime stamps it).
struct ParameterEvent {
  std::string node;  ///< the store's node name
  std::vector<Parameter> new_parameters;
  std::vector<Parameter> changed_parameters;
  std::vector<Parameter> deleted_parameters;
};

/// Unknown parameter, bad declaration, or an override/default that fails validation.
class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ParameterStore;

/// Keeps an on-set callback registered for its lifetime (move-only). Safe to destroy after
/// the store.
class CallbackHandle {
 public:
  CallbackHandle() = default;
  CallbackHandle(CallbackHandle&& other) noexcept;
  CallbackHandle& operator=(CallbackHandle&& other) noexcept;
  CallbackHandle(const CallbackHandle&) = delete;
  CallbackHandle& operator=(const CallbackHandle&) = delete;
  ~CallbackHandle();
  /// Unregisters now (idempotent).
  void reset();

 private:
  friend class ParameterStore;
  struct Registry;
  CallbackHandle(std::weak_ptr<Registry> registry, std::uint64_t id);
  std::weak_ptr<Registry> registry_;
  std::uint64_t id_ = 0;
};

/// The parameters of one node. Thread-safe; declare() and set() are serialised. Callbacks and
/// event listeners run outside the data lock, so they may call get()/has()/list(); a set()
/// from inside one is rejected (as rclcpp does) and a declare() or set_overrides() throws,
/// rather than deadlocking.
class ParameterStore {
 public:
  using SetCallback = std::function<SetResult(const std::vector<Parameter>& parameters)>;
  using EventListener = std::function<void(const ParameterEvent& event)>;

  explicit ParameterStore(std::string node_name);
  ~ParameterStore();
  ParameterStore(const ParameterStore&) = delete;
  ParameterStore& operator=(const ParameterStore&) = delete;

  const std::string& node_name() const { return node_name_; }

  /// Overrides applied at declaration; for one name, the LAST matching entry wins, so pass
  /// file values first and command-line values after them (parse_parameter_args() returns
  /// them in that order). Replaces any earlier overrides.
  void set_overrides(std::vector<ParameterOverride> overrides);

  /// Declares a parameter and returns its value: the winning override if any, otherwise
  /// @p default_value. The value is validated like a set (type, range, then the on-set
  /// callbacks, as rclcpp does; read-only does not apply). Emits an event with the parameter
  /// in new_parameters.
  /// @throws ParameterError for a duplicate name, an inconsistent descriptor, or an invalid
  ///         default/override — the message names the parameter, the value, the rule and
  ///         the value's source: "alpha = -3: must be in [0, 1000] (config/c.yaml:7)",
  ///         "(--param)" or "(default value)".
  ParameterValue declare(ParameterDescriptor descriptor, ParameterValue default_value);

  bool has(std::string_view name) const;
  /// @throws ParameterError "foo: no such parameter"
  ParameterValue get(std::string_view name) const;
  /// Typed get. T is one of the ParameterValue alternatives; a double may be read from an
  /// integer value. @throws ParameterError for unknown names and other type mismatches.
  template <class T>
  T get_as(std::string_view name) const;

  /// Atomic: validates every entry (unknown name, read-only, type, range), then asks the
  /// on-set callbacks in registration order; only if all pass are all values stored, and one
  /// event lists them in changed_parameters. An integer value is stored as double for a
  /// double parameter; an empty array fits any array type.
  SetResult set(const std::vector<Parameter>& parameters);
  /// ROS 2 set_parameters semantics: each entry is an independent atomic set.
  std::vector<SetResult> set_individually(const std::vector<Parameter>& parameters);

  /// Registers a veto on every set and declaration. The callback receives the values as they
  /// would be stored; returning successful = false (or throwing: what() is the reason) makes
  /// the whole set fail with that reason. Once the handle is reset or destroyed the callback
  /// is never called again (reset() waits for a set that is calling it).
  [[nodiscard]] CallbackHandle add_on_set_callback(SetCallback callback);
  /// Adds a listener called after every successful set and declaration (serialised, in the
  /// order of the changes). Listeners live as long as the store; exceptions they throw are
  /// swallowed (the change has already happened).
  void on_event(EventListener listener);

  /// Names equal to @p prefix or starting with "<prefix>." (all when empty; a trailing '.'
  /// in @p prefix is ignored), sorted.
  std::vector<std::string> list(std::string_view prefix = {}) const;
  /// @throws ParameterError for an unknown name.
  std::vector<ParameterDescriptor> describe(const std::vector<std::string>& names) const;
  /// Overrides whose name was never declared (typos in files or on the command line).
  std::vector<ParameterOverride> unused_overrides() const;

 private:
  struct Entry {
    ParameterDescriptor descriptor;
    ParameterValue value;
  };
  /// Checks @p value against @p descriptor; returns the value to store (int → double).
  static ParameterValue validate(const ParameterDescriptor& descriptor, const ParameterValue& value,
                                 std::string& error);
  SetResult apply_set(const std::vector<Parameter>& parameters);      // write_mutex_ held
  SetResult ask_callbacks(const std::vector<Parameter>& parameters);  // write_mutex_ held
  void emit(const ParameterEvent& event);

  const std::string node_name_;
  std::shared_ptr<CallbackHandle::Registry> callbacks_;
  std::mutex listeners_mutex_;
  std::vector<EventListener> listeners_;
  // write_mutex_ serialises declare/set (validation, callbacks, events); mutex_ guards the data.
  std::mutex write_mutex_;
  std::atomic<std::thread::id> writer_{};  // thread holding write_mutex_, to reject re-entrant sets
  mutable std::mutex mutex_;
  std::map<std::string, Entry, std::less<>> entries_;
  std::vector<ParameterOverride> overrides_;
  std::vector<bool> override_used_;
};

namespace detail {
template <class T>
inline constexpr bool kIsParameterAlternative =
    std::is_same_v<T, bool> || std::is_same_v<T, std::int64_t> || std::is_same_v<T, double> ||
    std::is_same_v<T, std::string> || std::is_same_v<T, std::vector<bool>> ||
    std::is_same_v<T, std::vector<std::int64_t>> || std::is_same_v<T, std::vector<double>> ||
    std::is_same_v<T, std::vector<std::string>>;
template <class T>
constexpr ParameterType parameter_type_of() {
  if constexpr (std::is_same_v<T, bool>) return ParameterType::Bool;
  if constexpr (std::is_same_v<T, std::int64_t>) return ParameterType::Integer;
  if constexpr (std::is_same_v<T, double>) return ParameterType::Double;
  if constexpr (std::is_same_v<T, std::string>) return ParameterType::String;
  if constexpr (std::is_same_v<T, std::vector<bool>>) return ParameterType::BoolArray;
  if constexpr (std::is_same_v<T, std::vector<std::int64_t>>) return ParameterType::IntegerArray;
  if constexpr (std::is_same_v<T, std::vector<double>>) return ParameterType::DoubleArray;
  return ParameterType::StringArray;
}
[[noreturn]] void throw_type_mismatch(std::string_view name, ParameterType wanted,
                                      const ParameterValue& value);
}  // namespace detail

template <class T>
T ParameterStore::get_as(std::string_view name) const {
  static_assert(detail::kIsParameterAlternative<T>, "T must be a ParameterValue alternative");
  const ParameterValue value = get(name);
  if (const T* typed = std::get_if<T>(&value)) return *typed;
  if constexpr (std::is_same_v<T, double>) {
    if (const auto* integer = std::get_if<std::int64_t>(&value)) return static_cast<double>(*integer);
  }
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    if (const auto* integers = std::get_if<std::vector<std::int64_t>>(&value)) {
      return std::vector<double>(integers->begin(), integers->end());
    }
  }
  detail::throw_type_mismatch(name, detail::parameter_type_of<T>(), value);
}

}  // namespace ddc::core
