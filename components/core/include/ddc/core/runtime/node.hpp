#pragma once
/// @file
/// A lifecycle node on DDS (the rclcpp_lifecycle::LifecycleNode of this project).
///
/// @code
/// class Talker : public ddc::core::Node {
///  public:
///   Talker(std::shared_ptr<ddc::core::Context> c, ddc::core::NodeOptions o) : Node(std::move(c), std::move(o)) {
///     rate_hz_ = declare<double>(ddc::core::ParameterSpec("rate_hz", "publish rate [Hz]").range(0.1, 100), 2.0);
///   }
///   CallbackReturn on_configure(State) override {
///     pub_ = create_publisher<ddc_msgs::msg::Counter>("counter", ddc::core::qos::kCommand);
///     return CallbackReturn::Success;
///   }
///   CallbackReturn on_activate(State) override {
///     const auto period = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(1 / rate_hz_));
///     timer_ = create_timer(period, [this] { pub_->publish(...); });
///     return CallbackReturn::Success;
///   }
///   ...
/// };
/// int main(int argc, char** argv) { return ddc::core::run_node<Talker>(argc, argv, "talker"); }
/// @endcode
///
/// Threading: everything a node does — lifecycle callbacks, subscription callbacks, service
/// handlers, timers — runs one at a time on the node's own executor thread (or, for
/// subscriptions that ask for Dispatch::InlineWhenIdle, on a DDS thread while the node is idle,
/// still one at a time), so node code needs no locks. Several nodes may share one Context (one DomainParticipant) in a process; each has
/// its own name, parameters, lifecycle and thread.
///
/// Every node serves, as ROS 2 names them, `<node>/get_state`, `<node>/change_state`,
/// `<node>/get_available_transitions`, `<node>/list_parameters`, `<node>/get_parameters`,
/// `<node>/describe_parameters` and `<node>/set_parameters_atomically`; publishes
/// `<node>/transition_event` (with the reason of a failure), `parameter_events`, and its status on
/// `diagnostics` at 1 Hz and on change; and, with the parameter use_sim_time, follows `clock`.
///
/// From start() to stop() every node also publishes its heartbeat on `bond`
/// (ddc_msgs/Heartbeat: name, a random 64-bit incarnation per Node instance, pid, lifecycle
/// state id) every kHeartbeatPeriod of wall time, in every lifecycle state: the bond a lifecycle
/// manager watches to tell a dead process from a live one and a respawned one from a late one.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <mutex>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ddc/core/lifecycle.hpp"
#include "ddc/core/log.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/executor.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/core/runtime/service.hpp"

namespace ddc::core {

struct NodeOptions {
  std::string name;  ///< node name, [A-Za-z_][A-Za-z0-9_]* segments joined by '/'
  /// Applied when parameters are declared (file values first, command line after: last wins).
  std::vector<ParameterOverride> parameter_overrides;
};

/// A ParameterDescriptor built in one expression (designated initializers that skip members
/// trip -Wmissing-field-initializers):
/// `declare<double>(ParameterSpec("rate_hz", "publish rate [Hz]").range(0.1, 100), 2.0)`.
struct ParameterSpec : ParameterDescriptor {
  ParameterSpec(std::string parameter_name, std::string text) {
    name = std::move(parameter_name);
    description = std::move(text);
  }
  /// Inclusive range for a double (array); step 0 = any value.
  ParameterSpec& range(double from, double to, double step = 0) {
    floating_point_range = FloatingPointRange{from, to, step};
    return *this;
  }
  /// Inclusive range for an integer (array); step 0 = any value.
  ParameterSpec& integer_range_of(std::int64_t from, std::int64_t to, std::int64_t step = 0) {
    integer_range = IntegerRange{from, to, step};
    return *this;
  }
  /// Settable only by overrides (file, command line) at declaration.
  ParameterSpec& read_only_value() {
    read_only = true;
    return *this;
  }
  ParameterSpec& constraints(std::string text) {
    additional_constraints = std::move(text);
    return *this;
  }
};

/// diagnostic_msgs/DiagnosticStatus levels.
enum class DiagnosticLevel : std::uint8_t { Ok = 0, Warn = 1, Error = 2, Stale = 3 };

class Node {
 public:
  // So that derived nodes can write the callback signatures unqualified.
  using CallbackReturn = ddc::core::CallbackReturn;
  using State = ddc::core::State;

  /// How long a lifecycle transition requested through trigger() may take.
  static constexpr std::chrono::seconds kTransitionTimeout{30};
  /// A `clock` sample this far behind the node's sim time is a restarted simulation (followed,
  /// sim timers restarted); a less old one is a reordered sample (ignored).
  static constexpr std::chrono::milliseconds kSimTimeResetThreshold{500};
  /// Period of the `bond` heartbeat, wall clock (10 Hz, as nav2's bond).
  static constexpr std::chrono::milliseconds kHeartbeatPeriod{100};

  /// Creates the node's services and publishers and declares `use_sim_time`. The executor does
  /// not run until start() (make_node() calls it), so no callback reaches a half-built node.
  /// @throws NameError for a bad name, DdsError, ParameterError for a bad use_sim_time override.
  Node(std::shared_ptr<Context> context, NodeOptions options);
  virtual ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  // --- lifecycle callbacks (default: Success). They run on the executor thread. ----------
  virtual CallbackReturn on_configure(State previous);
  virtual CallbackReturn on_activate(State previous);
  virtual CallbackReturn on_deactivate(State previous);
  virtual CallbackReturn on_cleanup(State previous);
  virtual CallbackReturn on_shutdown(State previous);
  virtual CallbackReturn on_error(State previous);

  const std::string& name() const { return name_; }
  const Logger& log() const { return logger_; }
  Context& context() { return *context_; }
  State state() const { return machine_.state(); }
  /// Random per Node instance: a respawned node heartbeats with a new one.
  std::uint64_t incarnation() const { return incarnation_; }

  /// Runs a transition on the executor thread and waits for it (inline when called from it).
  TransitionResult trigger(Transition transition);
  /// For lifecycle callbacks: the reason text of the Failure/Error being returned.
  void set_transition_reason(std::string reason) { machine_.set_reason(std::move(reason)); }
  /// Node-raised error while inactive/active (e.g. a device fault); runs on_error.
  TransitionResult raise_error(std::string reason);

  // --- parameters --------------------------------------------------------------------------
  ParameterStore& parameters() { return parameters_; }
  const ParameterStore& parameters() const { return parameters_; }
  /// Declares a parameter of type T (a ParameterValue alternative) and returns its value.
  /// @throws ParameterError (names the parameter, value and override source).
  template <class T>
  T declare(ParameterDescriptor descriptor, T default_value) {
    const std::string name = descriptor.name;
    parameters_.declare(std::move(descriptor), ParameterValue(std::move(default_value)));
    return parameters_.get_as<T>(name);
  }
  template <class T>
  T get(std::string_view name) const { return parameters_.get_as<T>(name); }
  /// The callback runs on the executor thread for remote sets; returning successful = false
  /// rejects the whole set with its reason.
  [[nodiscard]] CallbackHandle add_on_set_parameters_callback(ParameterStore::SetCallback callback) {
    return parameters_.add_on_set_callback(std::move(callback));
  }

  // --- communication -----------------------------------------------------------------------
  /// A lifecycle publisher: publish() sends only while the node is activating or active.
  template <class T>
  std::shared_ptr<Publisher<T>> create_publisher(std::string_view topic, const QosProfile& qos) {
    const std::string resolved = resolve_name(topic, name_);
    auto publisher = std::make_shared<Publisher<T>>(context_, dds_topic_name(resolved), qos, active_);
    const std::lock_guard lock(publishers_mutex_);
    std::erase_if(publisher_matches_, [](const PublisherMatches& m) { return !m.matched(); });
    publisher_matches_.push_back({resolved, [weak = std::weak_ptr<Publisher<T>>(publisher)]() -> std::optional<int> {
                                    const auto p = weak.lock();
                                    return p ? std::optional<int>(p->matched_subscriptions()) : std::nullopt;
                                  }});
    return publisher;
  }
  /// The subscriptions the writers of this node's live publishers on @p topic ("~/x" resolves as
  /// in create_publisher) have matched, as rclcpp's count_subscribers. It is the writer side:
  /// a subscriber that sees a match may not be matched by the writer yet, and a volatile sample
  /// published before that does not reach it.
  int count_subscribers(std::string_view topic) const {
    const std::string resolved = resolve_name(topic, name_);
    const std::lock_guard lock(publishers_mutex_);
    int count = 0;
    for (const PublisherMatches& m : publisher_matches_) {
      if (m.topic == resolved) count += m.matched().value_or(0);
    }
    return count;
  }
  /// @p callback runs for every valid sample, serialised with the node's other callbacks, on
  /// the executor thread (or see Dispatch::InlineWhenIdle).
  template <class T>
  std::shared_ptr<Subscription<T>> create_subscription(std::string_view topic, const QosProfile& qos,
                                                       std::function<void(const T&)> callback,
                                                       Dispatch dispatch = Dispatch::Executor) {
    return std::make_shared<Subscription<T>>(context_, dds_topic_name(resolve_name(topic, name_)), qos,
                                             std::move(callback), &executor_, dispatch);
  }
  /// Every @p period of node time (sim time when use_sim_time is true), first after one period.
  std::shared_ptr<Timer> create_timer(std::chrono::nanoseconds period, std::function<void()> callback);
  /// Every @p period of steady wall time, whatever use_sim_time says.
  std::shared_ptr<Timer> create_wall_timer(std::chrono::nanoseconds period, std::function<void()> callback) {
    return executor_.add_wall_timer(period, std::move(callback));
  }
  /// Serves `<service>` ("~/train" → "<node>/train"); @p handler runs serialised with the
  /// node's other callbacks, on the executor thread (or see Dispatch::InlineWhenIdle).
  template <class Req, class Rep>
  std::shared_ptr<Service<Req, Rep>> create_service(std::string_view service,
                                                    std::function<Rep(const Req&)> handler,
                                                    Dispatch dispatch = Dispatch::Executor) {
    return std::make_shared<Service<Req, Rep>>(context_, resolve_name(service, name_), std::move(handler),
                                               &executor_, dispatch);
  }
  /// A client; its call() blocks, so call it from another thread than this node's executor
  /// when the server is this node.
  template <class Req, class Rep>
  std::shared_ptr<Client<Req, Rep>> create_client(std::string_view service) {
    return std::make_shared<Client<Req, Rep>>(context_, resolve_name(service, name_));
  }

  // --- clock -------------------------------------------------------------------------------
  bool use_sim_time() const { return use_sim_time_; }
  /// Factor on a timeout that guards a wall-clock delay (a stale stream, a deadman): the
  /// parameter sim_timeout_scale under use_sim_time, else 1. A simulation at real-time factor
  /// R runs R sim seconds per wall second, and a node's scheduling jitter is wall time; so a
  /// 0.3 s staleness bound read in sim seconds would be 30 ms of wall time at R = 10 and trip on
  /// every scheduler hiccup. Scaled by R it keeps its 0.3 s of wall time — what guards a real
  /// robot (on wall time, the scale is 1).
  double timeout_scale() const { return use_sim_time_ ? sim_timeout_scale_ : 1.0; }
  /// ns since the Unix epoch (wall), or the latest `clock` time (0 before the first sample; it
  /// goes back when the simulation restarts, see kSimTimeResetThreshold).
  std::int64_t now_ns() const;
  builtin_interfaces::msg::Time now() const;
  /// Under use_sim_time: steady (wall) time since `clock` last advanced — since construction
  /// before the first sample. A stalled clock freezes every sim timer and staleness check of
  /// the node, so a node whose safety depends on time passing watches this on a wall timer.
  /// std::nullopt without use_sim_time.
  std::optional<std::chrono::nanoseconds> sim_clock_silence() const;

  // --- diagnostics ---------------------------------------------------------------------------
  /// Sets this node's status (published at once when it changed, and at 1 Hz). The lifecycle
  /// state is always added as key "state".
  void set_diagnostic(DiagnosticLevel level, std::string message,
                      std::vector<std::pair<std::string, std::string>> values = {});

  Executor& executor() { return executor_; }
  /// Starts the executor and the heartbeat (idempotent). make_node() calls it.
  void start();
  /// Stops the heartbeat and the executor: no callback runs after this returns. Must be called
  /// before a derived node is destroyed (make_node()'s deleter does it). Idempotent.
  void stop();

 private:
  void on_transition(const TransitionEvent& event);
  void publish_diagnostics();
  void publish_heartbeat();
  void create_services();
  LifecycleStateMachine::Callbacks lifecycle_callbacks();

  std::shared_ptr<Context> context_;
  std::string name_;
  Logger logger_;
  Executor executor_;
  /// True while activating or active: the gate of every lifecycle publisher.
  std::shared_ptr<std::atomic<bool>> active_ = std::make_shared<std::atomic<bool>>(false);
  Publisher<rcl_interfaces::msg::ParameterEvent> parameter_events_;
  Publisher<ddc_msgs::msg::TransitionEvent> transition_events_;
  Publisher<diagnostic_msgs::msg::DiagnosticArray> diagnostics_;
  ParameterStore parameters_;
  LifecycleStateMachine machine_;
  bool use_sim_time_ = false;
  double sim_timeout_scale_ = 1.0;
  double security_expiry_warning_s_ = 0.0;
  std::atomic<std::int64_t> sim_now_ns_{0};
  std::atomic<std::int64_t> clock_advanced_steady_ns_{0};  ///< steady clock at the last advance
  std::shared_ptr<Subscription<rosgraph_msgs::msg::Clock>> clock_;

  std::mutex diagnostic_mutex_;
  DiagnosticLevel diagnostic_level_ = DiagnosticLevel::Ok;
  std::string diagnostic_message_ = "ok";
  std::vector<std::pair<std::string, std::string>> diagnostic_values_;
  std::shared_ptr<Timer> diagnostic_timer_;

  std::vector<std::shared_ptr<void>> services_;
  /// A publisher create_publisher() made: its resolved topic and its matches (nullopt once gone).
  struct PublisherMatches {
    std::string topic;
    std::function<std::optional<int>()> matched;
  };
  mutable std::mutex publishers_mutex_;
  std::vector<PublisherMatches> publisher_matches_;

  const std::uint64_t incarnation_;
  Publisher<ddc_msgs::msg::Heartbeat> heartbeat_;
  /// Its own thread, not an executor timer: the bond says the process is alive, so a long
  /// transition or service handler on the executor must not silence it.
  std::jthread heartbeat_thread_;
};

/// Constructs a node, starts its executor, and returns it with a deleter that stops the
/// executor before the node is destroyed.
template <class NodeT, class... Args>
std::shared_ptr<NodeT> make_node(std::shared_ptr<Context> context, NodeOptions options, Args&&... args) {
  auto* node = new NodeT(std::move(context), std::move(options), std::forward<Args>(args)...);
  std::shared_ptr<NodeT> shared(node, [](NodeT* n) {
    n->stop();
    delete n;
  });
  shared->start();
  return shared;
}

}  // namespace ddc::core
