// The ROS 2 managed-node state machine, walked state by state and transition by transition.
// Modelled on rclcpp_lifecycle's test_callback_exceptions.cpp and test_state_machine_info.cpp.

#include <gtest/gtest.h>

#include <future>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/lifecycle.hpp"

namespace ddc::core {
namespace {

/// What a callback does when called.
enum class Behaviour { Succeed, Fail, Error, Throw };

constexpr std::string_view kFailureReason = "actuator not found";

/// "on_configure(unconfigured)": how Harness records a call. Built with += because GCC 12
/// reports a false -Wrestrict for "literal" + std::string here.
std::string call(std::string_view callback, State previous) {
  std::string text(callback);
  text += '(';
  text += label(previous);
  text += ')';
  return text;
}

/// A state machine whose callbacks behave as configured and record their calls, plus the
/// event stream it emitted.
class Harness {
 public:
  Harness() : machine_(make_callbacks(), [this](const TransitionEvent& e) { events.push_back(e); }) {}

  void set(const std::string& callback, Behaviour behaviour) { behaviour_[callback] = behaviour; }

  /// Drives a fresh machine (with succeeding callbacks) to @p target and forgets the events.
  void drive_to(State target) {
    const std::map<State, std::vector<Transition>> kPath = {
        {State::Unconfigured, {}},
        {State::Inactive, {Transition::Configure}},
        {State::Active, {Transition::Configure, Transition::Activate}},
        {State::Finalized, {Transition::UnconfiguredShutdown}},
    };
    for (const Transition t : kPath.at(target)) {
      const auto result = machine_.trigger(t);
      ASSERT_TRUE(result.succeeded()) << label(t) << ": " << result.reason;
    }
    ASSERT_EQ(machine_.state(), target);
    events.clear();
    calls.clear();
  }

  LifecycleStateMachine& machine() { return machine_; }

  std::vector<TransitionEvent> events;
  /// "on_configure(unconfigured)", ... in call order.
  std::vector<std::string> calls;

 private:
  std::function<CallbackReturn(State)> make(const std::string& name) {
    return [this, name](State previous) {
      calls.push_back(call(name, previous));
      const auto it = behaviour_.find(name);
      const Behaviour behaviour = it == behaviour_.end() ? Behaviour::Succeed : it->second;
      switch (behaviour) {
        case Behaviour::Succeed: return CallbackReturn::Success;
        case Behaviour::Fail:
          machine_.set_reason(std::string(kFailureReason));
          return CallbackReturn::Failure;
        case Behaviour::Error: machine_.set_reason(name + " hit an error"); return CallbackReturn::Error;
        case Behaviour::Throw: throw std::runtime_error(name + " threw");
      }
      return CallbackReturn::Success;
    };
  }
  LifecycleStateMachine::Callbacks make_callbacks() {
    return {make("on_configure"),  make("on_cleanup"),  make("on_activate"),
            make("on_deactivate"), make("on_shutdown"), make("on_error")};
  }

  std::map<std::string, Behaviour> behaviour_;
  LifecycleStateMachine machine_;
};

/// One valid transition: where it starts, which callback it runs, its transition state,
/// where success and failure lead, and its success result id.
struct Row {
  State start;
  Transition transition;
  std::string callback;
  State via;
  State on_success;
  State on_failure;
  std::uint8_t success_id;
};

const std::vector<Row>& table() {
  static const std::vector<Row> kTable = {
      {State::Unconfigured, Transition::Configure, "on_configure", State::Configuring, State::Inactive,
       State::Unconfigured, 10},
      {State::Inactive, Transition::Cleanup, "on_cleanup", State::CleaningUp, State::Unconfigured,
       State::Inactive, 20},
      {State::Inactive, Transition::Activate, "on_activate", State::Activating, State::Active,
       State::Inactive, 30},
      {State::Active, Transition::Deactivate, "on_deactivate", State::Deactivating, State::Inactive,
       State::Active, 40},
      // rcl's default state machine: a failed shutdown still finalizes.
      {State::Unconfigured, Transition::UnconfiguredShutdown, "on_shutdown", State::ShuttingDown,
       State::Finalized, State::Finalized, 50},
      {State::Inactive, Transition::InactiveShutdown, "on_shutdown", State::ShuttingDown, State::Finalized,
       State::Finalized, 50},
      {State::Active, Transition::ActiveShutdown, "on_shutdown", State::ShuttingDown, State::Finalized,
       State::Finalized, 50},
  };
  return kTable;
}

std::string describe(const Row& row) {
  return std::string(label(row.transition)) + " (id " + std::to_string(static_cast<int>(row.transition)) +
         ") from " + std::string(label(row.start));
}

void expect_event(const TransitionEvent& event, std::uint8_t id, std::string_view event_label, State start,
                  State goal, std::string_view reason = {}) {
  EXPECT_EQ(event.transition_id, id);
  EXPECT_EQ(event.transition_label, event_label);
  EXPECT_EQ(event.start, start) << label(event.start);
  EXPECT_EQ(event.goal, goal) << label(event.goal);
  EXPECT_EQ(event.reason, reason);
}

std::uint8_t id(Transition t) {
  return static_cast<std::uint8_t>(t);
}

TEST(Lifecycle, StartsUnconfigured) {
  const LifecycleStateMachine machine({}, {});
  EXPECT_EQ(machine.state(), State::Unconfigured);
}

TEST(Lifecycle, LabelsAndIdsAreThoseOfLifecycleMsgs) {
  const std::map<State, std::string_view> kStates = {{State::Unknown, "unknown"},
                                                     {State::Unconfigured, "unconfigured"},
                                                     {State::Inactive, "inactive"},
                                                     {State::Active, "active"},
                                                     {State::Finalized, "finalized"},
                                                     {State::Configuring, "configuring"},
                                                     {State::CleaningUp, "cleaningup"},
                                                     {State::ShuttingDown, "shuttingdown"},
                                                     {State::Activating, "activating"},
                                                     {State::Deactivating, "deactivating"},
                                                     {State::ErrorProcessing, "errorprocessing"}};
  for (const auto& [state, text] : kStates) EXPECT_EQ(label(state), text);
  EXPECT_EQ(static_cast<int>(State::ErrorProcessing), 15);

  EXPECT_EQ(label(Transition::Create), "create");
  EXPECT_EQ(label(Transition::Configure), "configure");
  EXPECT_EQ(label(Transition::Cleanup), "cleanup");
  EXPECT_EQ(label(Transition::Activate), "activate");
  EXPECT_EQ(label(Transition::Deactivate), "deactivate");
  EXPECT_EQ(label(Transition::UnconfiguredShutdown), "shutdown");
  EXPECT_EQ(label(Transition::InactiveShutdown), "shutdown");
  EXPECT_EQ(label(Transition::ActiveShutdown), "shutdown");
  EXPECT_EQ(label(Transition::Destroy), "destroy");

  EXPECT_EQ(transition_label(transition_id::kOnConfigureSuccess), "transition_success");
  EXPECT_EQ(transition_label(transition_id::kOnActivateFailure), "transition_failure");
  EXPECT_EQ(transition_label(transition_id::kOnShutdownError), "transition_error");
  EXPECT_EQ(transition_label(transition_id::kOnErrorSuccess), "transition_success");
  EXPECT_EQ(transition_label(transition_id::kRaiseError), "raise_error");
  EXPECT_EQ(transition_label(7), "shutdown");
  EXPECT_EQ(transition_label(9), "");
  EXPECT_EQ(transition_label(13), "");
  EXPECT_EQ(transition_label(70), "");
}

TEST(Lifecycle, TransitionFromLabelResolvesShutdownByTheCurrentState) {
  EXPECT_EQ(transition_from_label("shutdown", State::Unconfigured), Transition::UnconfiguredShutdown);
  EXPECT_EQ(transition_from_label("shutdown", State::Inactive), Transition::InactiveShutdown);
  EXPECT_EQ(transition_from_label("shutdown", State::Active), Transition::ActiveShutdown);
  EXPECT_EQ(transition_from_label("shutdown", State::Finalized), std::nullopt);
  EXPECT_EQ(transition_from_label("configure", State::Active), Transition::Configure);
  EXPECT_EQ(transition_from_label("deactivate", State::Unconfigured), Transition::Deactivate);
}

TEST(Lifecycle, TransitionFromLabelAcceptsNumericIdsAndRejectsAnythingElse) {
  EXPECT_EQ(transition_from_label("3", State::Inactive), Transition::Activate);
  EXPECT_EQ(transition_from_label("7", State::Active), Transition::ActiveShutdown);
  EXPECT_EQ(transition_from_label("0", State::Active), Transition::Create);
  EXPECT_EQ(transition_from_label("9", State::Active), std::nullopt);
  EXPECT_EQ(transition_from_label("10", State::Configuring), std::nullopt);
  EXPECT_EQ(transition_from_label("3x", State::Inactive), std::nullopt);
  EXPECT_EQ(transition_from_label("-1", State::Inactive), std::nullopt);
  EXPECT_EQ(transition_from_label("", State::Inactive), std::nullopt);
  EXPECT_EQ(transition_from_label("Activate", State::Inactive), std::nullopt);
}

TEST(Lifecycle, TransitionStatesAreThoseOfTheTable) {
  for (const Row& row : table()) EXPECT_EQ(transition_state(row.transition), row.via) << describe(row);
  EXPECT_EQ(transition_state(Transition::Create), State::Unknown);
  EXPECT_TRUE(is_primary(State::Finalized));
  EXPECT_FALSE(is_primary(State::ErrorProcessing));
  EXPECT_FALSE(is_primary(State::Unknown));
}

TEST(Lifecycle, EveryValidTransitionReachesItsGoalWhenTheCallbackSucceeds) {
  for (const Row& row : table()) {
    SCOPED_TRACE(describe(row));
    Harness h;
    h.drive_to(row.start);
    const TransitionResult result = h.machine().trigger(row.transition);
    EXPECT_TRUE(result.accepted);
    EXPECT_TRUE(result.succeeded());
    EXPECT_EQ(result.callback_result, CallbackReturn::Success);
    EXPECT_EQ(result.state, row.on_success);
    EXPECT_EQ(result.reason, "");
    EXPECT_EQ(h.machine().state(), row.on_success);
    EXPECT_EQ(h.calls, std::vector<std::string>{call(row.callback, row.start)});
    ASSERT_EQ(h.events.size(), 2U);
    expect_event(h.events[0], id(row.transition), label(row.transition), row.start, row.via);
    expect_event(h.events[1], row.success_id, "transition_success", row.via, row.on_success);
  }
}

TEST(Lifecycle, EveryInvalidTransitionIsRejectedWithoutAStateChangeOrEvent) {
  const std::vector<Transition> kAll = {
      Transition::Create,           Transition::Configure,      Transition::Cleanup,
      Transition::Activate,         Transition::Deactivate,     Transition::UnconfiguredShutdown,
      Transition::InactiveShutdown, Transition::ActiveShutdown, Transition::Destroy};
  int rejected = 0;
  for (const State start : {State::Unconfigured, State::Inactive, State::Active, State::Finalized}) {
    for (const Transition t : kAll) {
      bool valid = false;
      for (const Row& row : table()) valid = valid || (row.start == start && row.transition == t);
      if (valid) continue;
      SCOPED_TRACE(std::string(label(t)) + " from " + std::string(label(start)));
      Harness h;
      h.drive_to(start);
      const TransitionResult result = h.machine().trigger(t);
      EXPECT_FALSE(result.accepted);
      EXPECT_FALSE(result.succeeded());
      EXPECT_EQ(result.state, start);
      EXPECT_EQ(result.reason,
                "cannot '" + std::string(label(t)) + "' from '" + std::string(label(start)) + "'");
      EXPECT_EQ(h.machine().state(), start);
      EXPECT_TRUE(h.events.empty());
      EXPECT_TRUE(h.calls.empty());
      ++rejected;
    }
  }
  // 4 primary states x 9 transitions - 7 valid ones.
  EXPECT_EQ(rejected, 29);
}

TEST(Lifecycle, RejectionMessageNamesTheTransitionAndTheState) {
  LifecycleStateMachine machine({}, {});
  EXPECT_EQ(machine.trigger(Transition::Activate).reason, "cannot 'activate' from 'unconfigured'");
}

TEST(Lifecycle, CallbackFailureReturnsToThePreviousStateWithTheReason) {
  for (const Row& row : table()) {
    SCOPED_TRACE(describe(row));
    Harness h;
    h.drive_to(row.start);
    h.set(row.callback, Behaviour::Fail);
    const TransitionResult result = h.machine().trigger(row.transition);
    EXPECT_TRUE(result.accepted);
    EXPECT_FALSE(result.succeeded());
    EXPECT_EQ(result.callback_result, CallbackReturn::Failure);
    EXPECT_EQ(result.state, row.on_failure);
    EXPECT_EQ(result.reason, kFailureReason);
    EXPECT_EQ(h.machine().state(), row.on_failure);
    ASSERT_EQ(h.events.size(), 2U);
    expect_event(h.events[0], id(row.transition), label(row.transition), row.start, row.via);
    expect_event(h.events[1], row.success_id + 1, "transition_failure", row.via, row.on_failure,
                 kFailureReason);
  }
}

TEST(Lifecycle, CallbackErrorGoesThroughErrorProcessingToUnconfiguredWhenOnErrorSucceeds) {
  for (const Row& row : table()) {
    SCOPED_TRACE(describe(row));
    Harness h;
    h.drive_to(row.start);
    h.set(row.callback, Behaviour::Error);
    const TransitionResult result = h.machine().trigger(row.transition);
    const std::string reason = row.callback + " hit an error";
    EXPECT_TRUE(result.accepted);
    EXPECT_EQ(result.callback_result, CallbackReturn::Error);
    EXPECT_EQ(result.state, State::Unconfigured);
    EXPECT_EQ(result.reason, reason);
    EXPECT_EQ(h.machine().state(), State::Unconfigured);
    EXPECT_EQ(h.calls,
              (std::vector<std::string>{call(row.callback, row.start), call("on_error", row.start)}));
    ASSERT_EQ(h.events.size(), 3U);
    expect_event(h.events[0], id(row.transition), label(row.transition), row.start, row.via);
    expect_event(h.events[1], row.success_id + 2, "transition_error", row.via, State::ErrorProcessing,
                 reason);
    expect_event(h.events[2], transition_id::kOnErrorSuccess, "transition_success", State::ErrorProcessing,
                 State::Unconfigured);
  }
}

TEST(Lifecycle, CallbackExceptionIsAnErrorWhoseMessageBecomesTheReason) {
  for (const Row& row : table()) {
    SCOPED_TRACE(describe(row));
    Harness h;
    h.drive_to(row.start);
    h.set(row.callback, Behaviour::Throw);
    const TransitionResult result = h.machine().trigger(row.transition);
    const std::string reason = row.callback + " threw";
    EXPECT_TRUE(result.accepted);
    EXPECT_EQ(result.callback_result, CallbackReturn::Error);
    EXPECT_EQ(result.state, State::Unconfigured);
    EXPECT_EQ(result.reason, reason);
    ASSERT_EQ(h.events.size(), 3U);
    expect_event(h.events[1], row.success_id + 2, "transition_error", row.via, State::ErrorProcessing,
                 reason);
    expect_event(h.events[2], transition_id::kOnErrorSuccess, "transition_success", State::ErrorProcessing,
                 State::Unconfigured);
  }
}

TEST(Lifecycle, NonStandardExceptionIsAnErrorToo) {
  LifecycleStateMachine machine({.on_configure = [](State) -> CallbackReturn { throw 42; }}, {});
  const TransitionResult result = machine.trigger(Transition::Configure);
  EXPECT_EQ(result.callback_result, CallbackReturn::Error);
  EXPECT_EQ(result.reason, "unknown exception");
  EXPECT_EQ(machine.state(), State::Unconfigured);
}

TEST(Lifecycle, OnErrorFailureErrorOrExceptionFinalizes) {
  const std::vector<std::pair<Behaviour, std::uint8_t>> kCases = {
      {Behaviour::Fail, transition_id::kOnErrorFailure},
      {Behaviour::Error, transition_id::kOnErrorError},
      {Behaviour::Throw, transition_id::kOnErrorError}};
  const std::map<std::uint8_t, std::string_view> kLabels = {
      {transition_id::kOnErrorFailure, "transition_failure"},
      {transition_id::kOnErrorError, "transition_error"}};
  const std::map<Behaviour, std::string> kOnErrorReason = {{Behaviour::Fail, std::string(kFailureReason)},
                                                           {Behaviour::Error, "on_error hit an error"},
                                                           {Behaviour::Throw, "on_error threw"}};
  for (const Row& row : table()) {
    for (const auto& [behaviour, error_id] : kCases) {
      SCOPED_TRACE(describe(row) + ", on_error behaviour " + std::to_string(static_cast<int>(behaviour)));
      Harness h;
      h.drive_to(row.start);
      h.set(row.callback, Behaviour::Throw);
      h.set("on_error", behaviour);
      const TransitionResult result = h.machine().trigger(row.transition);
      EXPECT_EQ(result.callback_result, CallbackReturn::Error);
      EXPECT_EQ(result.state, State::Finalized);
      EXPECT_EQ(h.machine().state(), State::Finalized);
      EXPECT_EQ(result.reason, row.callback + " threw; on_error: " + kOnErrorReason.at(behaviour));
      ASSERT_EQ(h.events.size(), 3U);
      expect_event(h.events[2], error_id, kLabels.at(error_id), State::ErrorProcessing, State::Finalized,
                   kOnErrorReason.at(behaviour));
      EXPECT_TRUE(h.machine().available_transitions().empty());
    }
  }
}

TEST(Lifecycle, EmptyCallbacksSucceed) {
  LifecycleStateMachine machine({}, {});
  for (const Transition t : {Transition::Configure, Transition::Activate, Transition::Deactivate,
                             Transition::Cleanup, Transition::UnconfiguredShutdown}) {
    EXPECT_TRUE(machine.trigger(t).succeeded()) << label(t);
  }
  EXPECT_EQ(machine.state(), State::Finalized);
}

TEST(Lifecycle, AvailableTransitionsFollowTheTable) {
  const std::map<State, std::vector<Transition>> kExpected = {
      {State::Unconfigured, {Transition::Configure, Transition::UnconfiguredShutdown}},
      {State::Inactive, {Transition::Cleanup, Transition::Activate, Transition::InactiveShutdown}},
      {State::Active, {Transition::Deactivate, Transition::ActiveShutdown}},
      {State::Finalized, {}}};
  for (const auto& [state, expected] : kExpected) {
    Harness h;
    h.drive_to(state);
    EXPECT_EQ(h.machine().available_transitions(), expected) << label(state);
  }
}

TEST(Lifecycle, ReasonIsClearedBetweenTransitions) {
  int attempt = 0;
  LifecycleStateMachine* self = nullptr;
  LifecycleStateMachine machine({.on_configure =
                                     [&](State) {
                                       if (++attempt == 1) self->set_reason("first attempt failed");
                                       return CallbackReturn::Failure;
                                     }},
                                {});
  self = &machine;
  EXPECT_EQ(machine.trigger(Transition::Configure).reason, "first attempt failed");
  EXPECT_EQ(machine.trigger(Transition::Configure).reason, "");
}

TEST(Lifecycle, RaiseErrorFromActiveRunsOnErrorAndEndsUnconfigured) {
  Harness h;
  h.drive_to(State::Active);
  const TransitionResult result = h.machine().raise_error("CAN bus off");
  EXPECT_TRUE(result.accepted);
  EXPECT_EQ(result.callback_result, CallbackReturn::Error);
  EXPECT_EQ(result.state, State::Unconfigured);
  EXPECT_EQ(result.reason, "CAN bus off");
  EXPECT_EQ(h.calls, std::vector<std::string>{"on_error(active)"});
  ASSERT_EQ(h.events.size(), 2U);
  expect_event(h.events[0], transition_id::kRaiseError, "raise_error", State::Active, State::ErrorProcessing,
               "CAN bus off");
  expect_event(h.events[1], transition_id::kOnErrorSuccess, "transition_success", State::ErrorProcessing,
               State::Unconfigured);
}

TEST(Lifecycle, RaiseErrorFromInactiveFinalizesWhenOnErrorFails) {
  Harness h;
  h.drive_to(State::Inactive);
  h.set("on_error", Behaviour::Fail);
  const TransitionResult result = h.machine().raise_error("sensor lost");
  EXPECT_EQ(result.state, State::Finalized);
  EXPECT_EQ(result.reason, "sensor lost; on_error: " + std::string(kFailureReason));
  ASSERT_EQ(h.events.size(), 2U);
  expect_event(h.events[1], transition_id::kOnErrorFailure, "transition_failure", State::ErrorProcessing,
               State::Finalized, kFailureReason);
}

TEST(Lifecycle, RaiseErrorIsRejectedFromUnconfiguredAndFinalized) {
  for (const State state : {State::Unconfigured, State::Finalized}) {
    Harness h;
    h.drive_to(state);
    const TransitionResult result = h.machine().raise_error("late");
    EXPECT_FALSE(result.accepted);
    EXPECT_EQ(result.reason, "cannot raise an error in '" + std::string(label(state)) + "'");
    EXPECT_EQ(h.machine().state(), state);
    EXPECT_TRUE(h.events.empty());
    EXPECT_TRUE(h.calls.empty());
  }
}

TEST(Lifecycle, StateSeenFromInsideACallbackIsTheTransitionState) {
  std::vector<State> seen;
  LifecycleStateMachine* self = nullptr;
  const auto record = [&](State) {
    seen.push_back(self->state());
    return CallbackReturn::Success;
  };
  LifecycleStateMachine machine({record, record, record, record, record, record}, {});
  self = &machine;
  machine.trigger(Transition::Configure);
  machine.trigger(Transition::Activate);
  machine.trigger(Transition::Deactivate);
  machine.trigger(Transition::Cleanup);
  machine.trigger(Transition::UnconfiguredShutdown);
  EXPECT_EQ(seen, (std::vector<State>{State::Configuring, State::Activating, State::Deactivating,
                                      State::CleaningUp, State::ShuttingDown}));
}

TEST(Lifecycle, EventListenerSeesTheStateItIsToldAbout) {
  std::vector<State> seen;
  LifecycleStateMachine* self = nullptr;
  LifecycleStateMachine machine({}, [&](const TransitionEvent&) { seen.push_back(self->state()); });
  self = &machine;
  machine.trigger(Transition::Configure);
  EXPECT_EQ(seen, (std::vector<State>{State::Configuring, State::Inactive}));
}

TEST(Lifecycle, ReentrantTriggerFromACallbackIsRejected) {
  TransitionResult inner;
  LifecycleStateMachine* self = nullptr;
  LifecycleStateMachine machine({.on_configure =
                                     [&](State) {
                                       inner = self->trigger(Transition::UnconfiguredShutdown);
                                       return CallbackReturn::Success;
                                     }},
                                {});
  self = &machine;
  const TransitionResult outer = machine.trigger(Transition::Configure);
  EXPECT_FALSE(inner.accepted);
  EXPECT_EQ(inner.reason, "cannot 'shutdown' while in 'configuring': another transition is running");
  EXPECT_EQ(inner.state, State::Configuring);
  EXPECT_TRUE(outer.succeeded());
  EXPECT_EQ(machine.state(), State::Inactive);
}

TEST(Lifecycle, RaiseErrorFromInsideACallbackIsRejected) {
  TransitionResult inner;
  LifecycleStateMachine* self = nullptr;
  LifecycleStateMachine machine({.on_activate =
                                     [&](State) {
                                       inner = self->raise_error("nested");
                                       return CallbackReturn::Success;
                                     }},
                                {});
  self = &machine;
  machine.trigger(Transition::Configure);
  EXPECT_TRUE(machine.trigger(Transition::Activate).succeeded());
  EXPECT_FALSE(inner.accepted);
  EXPECT_EQ(machine.state(), State::Active);
}

TEST(Lifecycle, TriggerFromAnotherThreadDuringATransitionIsRejectedNotBlocked) {
  std::promise<void> entered;
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  LifecycleStateMachine machine({.on_configure =
                                     [&](State) {
                                       entered.set_value();
                                       released.wait();
                                       return CallbackReturn::Success;
                                     }},
                                {});
  std::thread configurer([&] { machine.trigger(Transition::Configure); });
  entered.get_future().wait();
  const TransitionResult concurrent = machine.trigger(Transition::UnconfiguredShutdown);
  const State during = machine.state();
  const std::vector<Transition> available_during = machine.available_transitions();
  release.set_value();
  configurer.join();
  EXPECT_FALSE(concurrent.accepted);
  EXPECT_EQ(concurrent.reason, "cannot 'shutdown' while in 'configuring': another transition is running");
  EXPECT_EQ(during, State::Configuring);
  EXPECT_TRUE(available_during.empty());
  EXPECT_EQ(machine.state(), State::Inactive);
}

TEST(Lifecycle, ThrowingEventListenerCannotLeaveTheMachineInATransitionState) {
  LifecycleStateMachine machine({},
                                [](const TransitionEvent&) { throw std::runtime_error("publisher gone"); });
  EXPECT_TRUE(machine.trigger(Transition::Configure).succeeded());
  EXPECT_EQ(machine.state(), State::Inactive);
  EXPECT_TRUE(machine.trigger(Transition::Activate).succeeded());
  EXPECT_EQ(machine.state(), State::Active);
}

TEST(Lifecycle, FullManagedNodeLifeEmitsTheExpectedEventSequence) {
  Harness h;
  const std::vector<Transition> kLife = {Transition::Configure, Transition::Activate, Transition::Deactivate,
                                         Transition::Cleanup, Transition::UnconfiguredShutdown};
  for (const Transition t : kLife) ASSERT_TRUE(h.machine().trigger(t).succeeded()) << label(t);
  std::vector<std::tuple<int, State, State>> seen;
  for (const auto& e : h.events) seen.emplace_back(e.transition_id, e.start, e.goal);
  const std::vector<std::tuple<int, State, State>> kExpected = {
      {1, State::Unconfigured, State::Configuring},  {10, State::Configuring, State::Inactive},
      {3, State::Inactive, State::Activating},       {30, State::Activating, State::Active},
      {4, State::Active, State::Deactivating},       {40, State::Deactivating, State::Inactive},
      {2, State::Inactive, State::CleaningUp},       {20, State::CleaningUp, State::Unconfigured},
      {5, State::Unconfigured, State::ShuttingDown}, {50, State::ShuttingDown, State::Finalized}};
  EXPECT_EQ(seen, kExpected);
}

}  // namespace
}  // namespace ddc::core
