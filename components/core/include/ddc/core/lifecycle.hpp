#pragma once
/// @file
/// The ROS 2 managed-node ("lifecycle") state machine, without any middleware.
///
/// State and transition ids and labels are those of lifecycle_msgs/State.msg and
/// lifecycle_msgs/Transition.msg, and the semantics follow the ROS 2 design article
/// "Managed nodes" and rclcpp_lifecycle, so a ROS 2 user (or `ros2 lifecycle`) sees
/// exactly what it expects.

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ddc::core {

/// lifecycle_msgs/State ids. 1..4 are primary states, 10..15 transition states.
enum class State : std::uint8_t {
  Unknown = 0,
  Unconfigured = 1,
  Inactive = 2,
  Active = 3,
  Finalized = 4,
  Configuring = 10,
  CleaningUp = 11,
  ShuttingDown = 12,
  Activating = 13,
  Deactivating = 14,
  ErrorProcessing = 15,
};

/// The externally requestable transitions (lifecycle_msgs/Transition ids 0..8).
/// There are three shutdowns, one per primary state they start from, all labelled "shutdown".
enum class Transition : std::uint8_t {
  Create = 0,
  Configure = 1,
  Cleanup = 2,
  Activate = 3,
  Deactivate = 4,
  UnconfiguredShutdown = 5,
  InactiveShutdown = 6,
  ActiveShutdown = 7,
  Destroy = 8,
};

/// Ids of the "result" transitions that leave a transition state, as published in
/// transition events (lifecycle_msgs/Transition.msg). Labels: "transition_success",
/// "transition_failure", "transition_error".
namespace transition_id {
inline constexpr std::uint8_t kOnConfigureSuccess = 10;
inline constexpr std::uint8_t kOnConfigureFailure = 11;
inline constexpr std::uint8_t kOnConfigureError = 12;
inline constexpr std::uint8_t kOnCleanupSuccess = 20;
inline constexpr std::uint8_t kOnCleanupFailure = 21;
inline constexpr std::uint8_t kOnCleanupError = 22;
inline constexpr std::uint8_t kOnActivateSuccess = 30;
inline constexpr std::uint8_t kOnActivateFailure = 31;
inline constexpr std::uint8_t kOnActivateError = 32;
inline constexpr std::uint8_t kOnDeactivateSuccess = 40;
inline constexpr std::uint8_t kOnDeactivateFailure = 41;
inline constexpr std::uint8_t kOnDeactivateError = 42;
inline constexpr std::uint8_t kOnShutdownSuccess = 50;
inline constexpr std::uint8_t kOnShutdownFailure = 51;
inline constexpr std::uint8_t kOnShutdownError = 52;
inline constexpr std::uint8_t kOnErrorSuccess = 60;
inline constexpr std::uint8_t kOnErrorFailure = 61;
inline constexpr std::uint8_t kOnErrorError = 62;
/// Not in lifecycle_msgs: a node-raised error while inactive/active (raise_error()),
/// published with label "raise_error". ROS 2 has no id for it; 90 is outside its ranges.
inline constexpr std::uint8_t kRaiseError = 90;
}  // namespace transition_id

/// "unconfigured", "inactive", "active", "finalized", "configuring", "cleaningup",
/// "shuttingdown", "activating", "deactivating", "errorprocessing", "unknown".
std::string_view label(State state);
/// "create", "configure", "cleanup", "activate", "deactivate", "shutdown" (all three), "destroy".
std::string_view label(Transition transition);
/// Label of any transition id that appears in events (primary or result), "" if unknown.
std::string_view transition_label(std::uint8_t transition_id);

/// True for Unconfigured, Inactive, Active and Finalized.
bool is_primary(State state);
/// The transition state a primary transition passes through (Configure → Configuring, ...).
State transition_state(Transition transition);

/// Resolves a request: a label ("configure", "shutdown" → the shutdown for @p current) or a
/// numeric id as text ("3"). Returns nullopt for anything else. Does not check validity
/// from @p current except to resolve "shutdown".
std::optional<Transition> transition_from_label(std::string_view label, State current);

/// Result of a lifecycle callback (rclcpp_lifecycle CallbackReturn SUCCESS/FAILURE/ERROR).
enum class CallbackReturn : std::uint8_t { Success = 0, Failure = 1, Error = 2 };

/// One step of the state machine (lifecycle_msgs/TransitionEvent without the timestamp).
/// A primary transition produces two events: start → transition state (id of the primary
/// transition), then transition state → result state (id of the result transition). The
/// error path adds errorprocessing → unconfigured/finalized.
struct TransitionEvent {
  std::uint8_t transition_id = 0;
  std::string transition_label;
  State start = State::Unknown;
  State goal = State::Unknown;
  std::string reason;  ///< why a callback failed or errored (set_reason() or exception text); "" on success
};

/// Outcome of trigger() / raise_error().
struct TransitionResult {
  bool accepted = false;  ///< false: the transition is not valid from the current state (or one is running)
  CallbackReturn callback_result = CallbackReturn::Success;  ///< of the transition's own callback
  State state = State::Unknown;                              ///< primary state after the whole transition
  /// Rejection, failure or error text; "" on success. On the error path it is the callback's
  /// reason, followed by "; on_error: <reason>" when on_error also reported one.
  std::string reason;
  /// True when the transition reached its goal state (accepted and the callback succeeded).
  bool succeeded() const { return accepted && callback_result == CallbackReturn::Success; }
};

/// The managed-node state machine. Starts in Unconfigured.
///
/// Callback results: Success → goal state; Failure → back to the start state; Error or an
/// exception (its what() becomes the reason) → ErrorProcessing → on_error, whose Success leads
/// to Unconfigured and whose Failure/Error/exception leads to Finalized. Shutdown is valid
/// from Unconfigured, Inactive and Active; as in rcl's default state machine it ends in
/// Finalized on success and on failure (error still goes through ErrorProcessing).
///
/// Thread-safe: state() may be called from anywhere, including from callbacks and event
/// listeners (it returns the transition state while a callback runs). Only one transition
/// runs at a time; a trigger() while another is running (from a callback or another thread)
/// is rejected, never blocked.
class LifecycleStateMachine {
 public:
  /// Each may be empty (treated as Success); designated initialisers may name any subset. Each receives the
  /// primary state the transition started from (on_error: the primary state before the failing transition).
  /// May throw.
  struct Callbacks {
    std::function<CallbackReturn(State previous)> on_configure{};
    std::function<CallbackReturn(State previous)> on_cleanup{};
    std::function<CallbackReturn(State previous)> on_activate{};
    std::function<CallbackReturn(State previous)> on_deactivate{};
    std::function<CallbackReturn(State previous)> on_shutdown{};
    std::function<CallbackReturn(State previous)> on_error{};
  };
  using EventListener = std::function<void(const TransitionEvent&)>;

  /// @param on_event called for every step, in order, outside the internal lock; may be
  ///        empty. Exceptions it throws are swallowed so a failing publisher cannot leave
  ///        the machine stuck in a transition state.
  LifecycleStateMachine(Callbacks callbacks, EventListener on_event);

  LifecycleStateMachine(const LifecycleStateMachine&) = delete;
  LifecycleStateMachine& operator=(const LifecycleStateMachine&) = delete;

  /// Current state (a transition state while a callback is running).
  State state() const;

  /// Runs @p transition to completion (callbacks included). Invalid transitions are rejected
  /// with no state change and no event: reason "cannot 'activate' from 'unconfigured'".
  TransitionResult trigger(Transition transition);

  /// Transitions valid from the current primary state, in id order (empty while transitioning
  /// and in Finalized).
  std::vector<Transition> available_transitions() const;

  /// Node-raised error while Inactive or Active: → ErrorProcessing (event id
  /// transition_id::kRaiseError, with @p reason) → on_error → Unconfigured or Finalized.
  /// Rejected (accepted = false) from any other state.
  TransitionResult raise_error(std::string reason);

  /// For callbacks: attach the reason text to the failure/error being returned. Cleared at
  /// the start of every transition; an exception's what() takes precedence.
  void set_reason(std::string reason);

 private:
  struct Outcome {
    CallbackReturn result;
    std::string reason;
  };
  Outcome run_callback(const std::function<CallbackReturn(State)>& callback, State previous);
  void enter(State state, std::uint8_t transition_id, State start, const std::string& reason);
  /// ErrorProcessing → on_error → Unconfigured/Finalized; returns the final state.
  State process_error(State previous, std::string& reason);
  const std::function<CallbackReturn(State)>& callback_for(Transition transition) const;

  Callbacks callbacks_;
  EventListener on_event_;
  mutable std::mutex mutex_;  // guards the three members below
  State state_ = State::Unconfigured;
  bool busy_ = false;
  std::string pending_reason_;
};

}  // namespace ddc::core
