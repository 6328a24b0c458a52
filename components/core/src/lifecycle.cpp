#include "ddc/core/lifecycle.hpp"

#include <array>
#include <charconv>
#include <exception>
#include <utility>

namespace ddc::core {
namespace {

constexpr std::string_view kSuccessLabel = "transition_success";
constexpr std::string_view kFailureLabel = "transition_failure";
constexpr std::string_view kErrorLabel = "transition_error";
constexpr std::string_view kRaiseErrorLabel = "raise_error";

/// One row of the ROS 2 transition table: where a primary transition may start, the
/// transition state it passes through, where success and failure lead, and the id of the
/// first of its three result transitions (success; failure = +1, error = +2).
struct TransitionSpec {
  Transition transition;
  State start;
  State via;
  State on_success;
  State on_failure;
  std::uint8_t result_id_base;
};

// Shutdown failure leads to Finalized, as in rcl's default state machine.
constexpr std::array<TransitionSpec, 7> kTable{{
    {Transition::Configure, State::Unconfigured, State::Configuring, State::Inactive, State::Unconfigured,
     transition_id::kOnConfigureSuccess},
    {Transition::Cleanup, State::Inactive, State::CleaningUp, State::Unconfigured, State::Inactive,
     transition_id::kOnCleanupSuccess},
    {Transition::Activate, State::Inactive, State::Activating, State::Active, State::Inactive,
     transition_id::kOnActivateSuccess},
    {Transition::Deactivate, State::Active, State::Deactivating, State::Inactive, State::Active,
     transition_id::kOnDeactivateSuccess},
    {Transition::UnconfiguredShutdown, State::Unconfigured, State::ShuttingDown, State::Finalized,
     State::Finalized, transition_id::kOnShutdownSuccess},
    {Transition::InactiveShutdown, State::Inactive, State::ShuttingDown, State::Finalized, State::Finalized,
     transition_id::kOnShutdownSuccess},
    {Transition::ActiveShutdown, State::Active, State::ShuttingDown, State::Finalized, State::Finalized,
     transition_id::kOnShutdownSuccess},
}};

const TransitionSpec* find_spec(Transition transition) {
  for (const auto& spec : kTable) {
    if (spec.transition == transition) return &spec;
  }
  return nullptr;
}

std::uint8_t id_of(Transition transition) {
  return static_cast<std::uint8_t>(transition);
}

std::uint8_t result_id(std::uint8_t base, CallbackReturn result) {
  return static_cast<std::uint8_t>(base + static_cast<std::uint8_t>(result));
}

}  // namespace

std::string_view label(State state) {
  switch (state) {
    case State::Unknown: return "unknown";
    case State::Unconfigured: return "unconfigured";
    case State::Inactive: return "inactive";
    case State::Active: return "active";
    case State::Finalized: return "finalized";
    case State::Configuring: return "configuring";
    case State::CleaningUp: return "cleaningup";
    case State::ShuttingDown: return "shuttingdown";
    case State::Activating: return "activating";
    case State::Deactivating: return "deactivating";
    case State::ErrorProcessing: return "errorprocessing";
  }
  return "unknown";
}

std::string_view label(Transition transition) {
  switch (transition) {
    case Transition::Create: return "create";
    case Transition::Configure: return "configure";
    case Transition::Cleanup: return "cleanup";
    case Transition::Activate: return "activate";
    case Transition::Deactivate: return "deactivate";
    case Transition::UnconfiguredShutdown:
    case Transition::InactiveShutdown:
    case Transition::ActiveShutdown: return "shutdown";
    case Transition::Destroy: return "destroy";
  }
  return "";
}

std::string_view transition_label(std::uint8_t transition_id) {
  if (transition_id <= id_of(Transition::Destroy)) {
    return label(static_cast<Transition>(transition_id));
  }
  if (transition_id == transition_id::kRaiseError) return kRaiseErrorLabel;
  const int group = transition_id / 10;
  if (group < 1 || group > 6) return "";
  switch (transition_id % 10) {
    case 0: return kSuccessLabel;
    case 1: return kFailureLabel;
    case 2: return kErrorLabel;
    default: return "";
  }
}

bool is_primary(State state) {
  return state == State::Unconfigured || state == State::Inactive || state == State::Active ||
         state == State::Finalized;
}

State transition_state(Transition transition) {
  const TransitionSpec* spec = find_spec(transition);
  return spec != nullptr ? spec->via : State::Unknown;
}

std::optional<Transition> transition_from_label(std::string_view text, State current) {
  if (text == "shutdown") {
    switch (current) {
      case State::Unconfigured: return Transition::UnconfiguredShutdown;
      case State::Inactive: return Transition::InactiveShutdown;
      case State::Active: return Transition::ActiveShutdown;
      default: return std::nullopt;
    }
  }
  for (const Transition t : {Transition::Create, Transition::Configure, Transition::Cleanup,
                             Transition::Activate, Transition::Deactivate, Transition::Destroy}) {
    if (text == label(t)) return t;
  }
  unsigned id = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, id);
  if (!text.empty() && ec == std::errc{} && ptr == end && id <= id_of(Transition::Destroy)) {
    return static_cast<Transition>(id);
  }
  return std::nullopt;
}

LifecycleStateMachine::LifecycleStateMachine(Callbacks callbacks, EventListener on_event)
    : callbacks_(std::move(callbacks)), on_event_(std::move(on_event)) {}

State LifecycleStateMachine::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::vector<Transition> LifecycleStateMachine::available_transitions() const {
  std::lock_guard lock(mutex_);
  std::vector<Transition> available;
  if (busy_) return available;
  for (const auto& spec : kTable) {
    if (spec.start == state_) available.push_back(spec.transition);
  }
  return available;
}

void LifecycleStateMachine::set_reason(std::string reason) {
  std::lock_guard lock(mutex_);
  pending_reason_ = std::move(reason);
}

const std::function<CallbackReturn(State)>& LifecycleStateMachine::callback_for(Transition transition) const {
  switch (transition) {
    case Transition::Configure: return callbacks_.on_configure;
    case Transition::Cleanup: return callbacks_.on_cleanup;
    case Transition::Activate: return callbacks_.on_activate;
    case Transition::Deactivate: return callbacks_.on_deactivate;
    default: return callbacks_.on_shutdown;
  }
}

LifecycleStateMachine::Outcome LifecycleStateMachine::run_callback(
    const std::function<CallbackReturn(State)>& callback, State previous) {
  {
    std::lock_guard lock(mutex_);
    pending_reason_.clear();
  }
  Outcome outcome{CallbackReturn::Success, {}};
  if (callback) {
    try {
      outcome.result = callback(previous);
    } catch (const std::exception& e) {
      outcome = {CallbackReturn::Error, e.what()};
    } catch (...) {
      outcome = {CallbackReturn::Error, "unknown exception"};
    }
  }
  std::lock_guard lock(mutex_);
  if (outcome.result != CallbackReturn::Success && outcome.reason.empty()) {
    outcome.reason = std::move(pending_reason_);
  }
  pending_reason_.clear();
  return outcome;
}

void LifecycleStateMachine::enter(State state, std::uint8_t id, State start, const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    state_ = state;
  }
  if (!on_event_) return;
  try {
    on_event_(TransitionEvent{id, std::string(transition_label(id)), start, state, reason});
  } catch (...) {
    // Publishing an event is best effort: the machine must never stay in a transition state.
  }
}

State LifecycleStateMachine::process_error(State previous, std::string& reason) {
  const Outcome outcome = run_callback(callbacks_.on_error, previous);
  const State final_state =
      outcome.result == CallbackReturn::Success ? State::Unconfigured : State::Finalized;
  if (!outcome.reason.empty()) reason += (reason.empty() ? "" : "; on_error: ") + outcome.reason;
  enter(final_state, result_id(transition_id::kOnErrorSuccess, outcome.result), State::ErrorProcessing,
        outcome.reason);
  return final_state;
}

namespace {
/// Clears the busy flag however the transition ends.
class BusyGuard {
 public:
  BusyGuard(std::mutex& mutex, bool& busy) : mutex_(mutex), busy_(busy) {}
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;
  ~BusyGuard() {
    std::lock_guard lock(mutex_);
    busy_ = false;
  }

 private:
  std::mutex& mutex_;
  bool& busy_;
};
}  // namespace

TransitionResult LifecycleStateMachine::trigger(Transition transition) {
  const TransitionSpec* spec = find_spec(transition);
  State start{};
  {
    std::lock_guard lock(mutex_);
    start = state_;
    if (busy_) {
      return {false, CallbackReturn::Success, state_,
              "cannot '" + std::string(label(transition)) + "' while in '" + std::string(label(state_)) +
                  "': another transition is running"};
    }
    if (spec == nullptr || spec->start != state_) {
      return {false, CallbackReturn::Success, state_,
              "cannot '" + std::string(label(transition)) + "' from '" + std::string(label(state_)) + "'"};
    }
    busy_ = true;
  }
  const BusyGuard guard(mutex_, busy_);

  enter(spec->via, id_of(transition), start, {});
  Outcome outcome = run_callback(callback_for(transition), start);
  const std::uint8_t result = result_id(spec->result_id_base, outcome.result);
  switch (outcome.result) {
    case CallbackReturn::Success:
      enter(spec->on_success, result, spec->via, {});
      return {true, outcome.result, spec->on_success, {}};
    case CallbackReturn::Failure:
      enter(spec->on_failure, result, spec->via, outcome.reason);
      return {true, outcome.result, spec->on_failure, std::move(outcome.reason)};
    case CallbackReturn::Error: break;
  }
  enter(State::ErrorProcessing, result, spec->via, outcome.reason);
  const State final_state = process_error(start, outcome.reason);
  return {true, CallbackReturn::Error, final_state, std::move(outcome.reason)};
}

TransitionResult LifecycleStateMachine::raise_error(std::string reason) {
  State start{};
  {
    std::lock_guard lock(mutex_);
    start = state_;
    if (busy_ || (state_ != State::Inactive && state_ != State::Active)) {
      return {false, CallbackReturn::Success, state_,
              "cannot raise an error in '" + std::string(label(state_)) + "'" +
                  (busy_ ? ": another transition is running" : "")};
    }
    busy_ = true;
  }
  const BusyGuard guard(mutex_, busy_);
  enter(State::ErrorProcessing, transition_id::kRaiseError, start, reason);
  const State final_state = process_error(start, reason);
  return {true, CallbackReturn::Error, final_state, std::move(reason)};
}

}  // namespace ddc::core
