// The node runtime inside one process: several nodes on one participant, lifecycle publishers,
// sim time, transition events, parameter events, names and QoS profiles.
#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/node.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace core = ddc::core;
namespace srv = ddc_srvs::srv;
constexpr auto kCallTimeout = 10s;

template <class Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

/// Collects samples of T from a DDS listener thread.
template <class T>
class Collector {
 public:
  Collector(std::shared_ptr<core::Context> context, const std::string& topic, const core::QosProfile& qos)
      : subscription_(std::move(context), core::dds_topic_name(topic), qos, [this](const T& m) {
          std::lock_guard lock(mutex_);
          samples_.push_back(m);
        }) {}
  std::vector<T> samples() {
    std::lock_guard lock(mutex_);
    return samples_;
  }
  int matched() const { return subscription_.matched_publishers(); }

 private:
  std::mutex mutex_;
  std::vector<T> samples_;
  core::Subscription<T> subscription_;
};

/// A node with one parameter, a lifecycle publisher, a node-clock timer and a configurable
/// on_configure result.
class TestNode : public core::Node {
 public:
  TestNode(std::shared_ptr<core::Context> c, core::NodeOptions o) : Node(std::move(c), std::move(o)) {
    declare<std::int64_t>(core::ParameterSpec("gain", "a test gain").integer_range_of(0, 100), 1);
    publisher_ = create_publisher<ddc_msgs::msg::Counter>("~/out", core::qos::kCommand);
  }
  CallbackReturn on_configure(core::State) override {
    if (fail_configure_) {
      set_transition_reason("gain " + std::to_string(get<std::int64_t>("gain")) + " is not supported");
      return CallbackReturn::Failure;
    }
    return CallbackReturn::Success;
  }
  bool publish(std::uint64_t count) {
    ddc_msgs::msg::Counter m;
    m.count(count);
    return publisher_->publish(m);
  }
  /// Runs on the executor thread (node state is only touched there).
  template <class F>
  auto on_executor(F f) {
    decltype(f()) result{};
    executor().run_sync([&] { result = f(); }, 5s);
    return result;
  }
  void start_timer(std::chrono::nanoseconds period) {
    executor().run_sync([&] { timer_ = create_timer(period, [this] { ++ticks_; }); }, 5s);
  }
  int ticks() { return on_executor([this] { return ticks_; }); }

  bool fail_configure_ = false;
  std::shared_ptr<core::Publisher<ddc_msgs::msg::Counter>> publisher_;

 private:
  std::shared_ptr<core::Timer> timer_;
  int ticks_ = 0;
};

std::shared_ptr<TestNode> make_test_node(std::shared_ptr<core::Context> c, std::string name,
                                         std::vector<core::ParameterOverride> overrides = {}) {
  return core::make_node<TestNode>(std::move(c), core::NodeOptions{std::move(name), std::move(overrides)});
}

template <class Req, class Rep>
Rep call(const std::shared_ptr<core::Context>& c, const std::string& service, Req request = {}) {
  core::Client<Req, Rep> client(c, service);
  return client.call(std::move(request), kCallTimeout);
}

std::string remote_state(const std::shared_ptr<core::Context>& c, const std::string& node) {
  return call<srv::GetState_Request, srv::GetState_Response>(c, node + "/get_state").current_state().label();
}

std::int64_t remote_gain(const std::shared_ptr<core::Context>& c, const std::string& node) {
  srv::GetParameters_Request req;
  req.names({"gain"});
  return call<srv::GetParameters_Request, srv::GetParameters_Response>(c, node + "/get_parameters", req)
      .values()
      .at(0)
      .integer_value();
}

TEST(RuntimeInProcess, TwoNodesShareOneParticipantWithSeparateParametersAndLifecycles) {
  ddc::test::use_loopback_domain(151);
  auto shared = core::Context::create();
  auto a = make_test_node(shared, "node_a");
  auto b = make_test_node(shared, "node_b");
  EXPECT_EQ(&a->context().participant(), &b->context().participant());

  auto tool = core::Context::create();  // a separate participant, as ddcctl would be
  srv::SetParametersAtomically_Request set;
  set.parameters({core::to_msg(core::Parameter{"gain", std::int64_t{42}})});
  const auto reply =
      call<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(tool, "node_a/set_parameters_atomically", set);
  ASSERT_TRUE(reply.result().successful()) << reply.result().reason();
  EXPECT_EQ(remote_gain(tool, "node_a"), 42);
  EXPECT_EQ(remote_gain(tool, "node_b"), 1);

  srv::ChangeState_Request configure;
  configure.transition().label("configure");
  const auto changed = call<srv::ChangeState_Request, srv::ChangeState_Response>(tool, "node_b/change_state", configure);
  ASSERT_TRUE(changed.success()) << changed.reason();
  EXPECT_EQ(remote_state(tool, "node_a"), "unconfigured");
  EXPECT_EQ(remote_state(tool, "node_b"), "inactive");
}

TEST(RuntimeInProcess, LifecyclePublisherSendsNothingWhileInactive) {
  ddc::test::use_loopback_domain(152);
  auto context = core::Context::create();
  auto node = make_test_node(context, "pub");
  Collector<ddc_msgs::msg::Counter> collector(core::Context::create(), "pub/out", core::qos::kCommand);
  ASSERT_TRUE(eventually([&] { return node->publisher_->matched_subscriptions() == 1; })) << "no match within 10 s";

  EXPECT_FALSE(node->publish(1)) << "unconfigured";
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  EXPECT_FALSE(node->publish(2)) << "inactive";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  EXPECT_TRUE(node->publish(3));
  ASSERT_TRUE(eventually([&] { return !collector.samples().empty(); })) << "no sample within 10 s while active";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  EXPECT_FALSE(node->publish(4)) << "deactivated";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  EXPECT_TRUE(node->publish(5));
  ASSERT_TRUE(eventually([&] { return collector.samples().size() >= 2; }));
  const auto samples = collector.samples();
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].count(), 3u);
  EXPECT_EQ(samples[1].count(), 5u);
}

TEST(RuntimeInProcess, CountSubscribersIsTheWriterSideMatchOfTheNodesLivePublishers) {
  ddc::test::use_loopback_domain(169);
  auto node = make_test_node(core::Context::create(), "counted");
  EXPECT_EQ(node->count_subscribers("~/out"), 0);
  EXPECT_EQ(node->count_subscribers("other"), 0);
  Collector<ddc_msgs::msg::Counter> first(core::Context::create(), "counted/out", core::qos::kCommand);
  Collector<ddc_msgs::msg::Counter> second(core::Context::create(), "counted/out", core::qos::kCommand);
  ASSERT_TRUE(eventually([&] { return node->count_subscribers("~/out") == 2; })) << "not 2 matches within 10 s";
  EXPECT_EQ(node->count_subscribers("counted/out"), 2) << "the resolved name counts the same";
  EXPECT_EQ(node->count_subscribers("other"), 0);
  node->publisher_.reset();
  EXPECT_EQ(node->count_subscribers("~/out"), 0) << "a released publisher counts nothing";
}

TEST(RuntimeInProcess, SimTimeTimersFireWhenTheClockPassesTheirDeadline) {
  ddc::test::use_loopback_domain(153);
  auto context = core::Context::create();
  auto node = make_test_node(context, "sim", {{{"use_sim_time", true}, "test"}});
  ASSERT_TRUE(node->use_sim_time());
  EXPECT_EQ(node->now_ns(), 0) << "sim time is 0 before the first clock sample";
  node->start_timer(100ms);  // deadlines at 0.1 s, 0.2 s, ... of sim time

  core::Publisher<rosgraph_msgs::msg::Clock> clock(core::Context::create(), "rt/clock", core::qos::kClock);
  ASSERT_TRUE(eventually([&] { return clock.matched_subscriptions() == 1; })) << "clock not matched within 10 s";
  auto advance_to = [&](std::int64_t ns) {
    rosgraph_msgs::msg::Clock c;
    c.clock(core::to_time_msg(ns));
    // The clock is best effort: repeat until the node has seen it.
    return eventually([&] {
      clock.publish(c);
      return node->now_ns() == ns;
    });
  };
  ASSERT_TRUE(advance_to(50'000'000));
  EXPECT_EQ(node->ticks(), 0) << "0.05 s: before the first deadline";
  ASSERT_TRUE(advance_to(100'000'000));
  EXPECT_EQ(node->ticks(), 1) << "0.1 s";
  ASSERT_TRUE(advance_to(350'000'000));
  EXPECT_EQ(node->ticks(), 2) << "a jump over several periods fires once";
  ASSERT_TRUE(advance_to(399'000'000));
  EXPECT_EQ(node->ticks(), 2) << "the next deadline is 0.4 s";
  ASSERT_TRUE(advance_to(400'000'000));
  EXPECT_EQ(node->ticks(), 3);

  // A slightly older sample (best-effort reordering) is ignored.
  rosgraph_msgs::msg::Clock older;
  older.clock(core::to_time_msg(390'000'000));
  for (int i = 0; i < 20; ++i) {
    clock.publish(older);
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(node->now_ns(), 400'000'000) << "a 10 ms older sample is reordering, not a restart";
  // A restarted simulation: the node follows the clock back and the timer restarts from there.
  ASSERT_TRUE(advance_to(10'000'000'000));
  EXPECT_EQ(node->ticks(), 4);
  ASSERT_TRUE(advance_to(1'000'000'000)) << "a jump back of 9 s is followed";
  EXPECT_EQ(node->ticks(), 4);
  ASSERT_TRUE(advance_to(1'050'000'000));
  EXPECT_EQ(node->ticks(), 4) << "next deadline: 1 s + one period";
  ASSERT_TRUE(advance_to(1'100'000'000));
  EXPECT_EQ(node->ticks(), 5) << "the timer runs again after the restart";
}

TEST(RuntimeInProcess, FailedTransitionIsPublishedWithItsReasonAndRepliedToTheClient) {
  ddc::test::use_loopback_domain(154);
  auto context = core::Context::create();
  auto node = make_test_node(context, "failing");
  node->on_executor([&] { return node->fail_configure_ = true; });
  auto tool = core::Context::create();
  Collector<ddc_msgs::msg::TransitionEvent> events(tool, "failing/transition_event", core::qos::kEvent);
  ASSERT_TRUE(eventually([&] { return events.matched() == 1; }));

  srv::ChangeState_Request configure;
  configure.transition().id(1);
  // Our reader matching does not mean the node's writer has matched it yet (discovery runs
  // separately in each direction), so early events may miss it: fail configure until two arrive.
  ASSERT_TRUE(eventually([&] {
    const auto reply = call<srv::ChangeState_Request, srv::ChangeState_Response>(tool, "failing/change_state", configure);
    EXPECT_FALSE(reply.success());
    EXPECT_EQ(reply.reason(), "gain 1 is not supported");
    EXPECT_EQ(reply.current_state().label(), "unconfigured");
    return events.samples().size() >= 2;
  }));
  auto e = events.samples();
  e.erase(e.begin(), e.end() - 2);
  EXPECT_EQ(e[0].start_state().label(), "unconfigured");
  EXPECT_EQ(e[0].goal_state().label(), "configuring");
  EXPECT_EQ(e[1].transition().label(), "transition_failure");
  EXPECT_EQ(e[1].goal_state().label(), "unconfigured");
  EXPECT_EQ(e[1].reason(), "gain 1 is not supported");
}

/// A node whose on_configure may throw and whose on_error returns what the test chose.
class FaultyNode : public core::Node {
 public:
  static constexpr const char* kConfigureError = "CAN interface can0 not found";
  static constexpr const char* kOnErrorReason = "cannot release the CAN bus";

  FaultyNode(std::shared_ptr<core::Context> c, core::NodeOptions o, bool throw_on_configure,
             CallbackReturn on_error_result)
      : Node(std::move(c), std::move(o)), throw_on_configure_(throw_on_configure), on_error_result_(on_error_result) {
    publisher_ = create_publisher<ddc_msgs::msg::Counter>("~/out", core::qos::kCommand);
  }
  CallbackReturn on_configure(core::State) override {
    if (throw_on_configure_) throw std::runtime_error(kConfigureError);
    return CallbackReturn::Success;
  }
  CallbackReturn on_error(core::State previous) override {
    error_previous_ = previous;
    ++errors_;
    if (on_error_result_ != CallbackReturn::Success) set_transition_reason(kOnErrorReason);
    return on_error_result_;
  }
  bool publish() { return publisher_->publish(ddc_msgs::msg::Counter()); }

  std::atomic<int> errors_{0};
  std::atomic<core::State> error_previous_{core::State::Unknown};

 private:
  bool throw_on_configure_;
  CallbackReturn on_error_result_;
  std::shared_ptr<core::Publisher<ddc_msgs::msg::Counter>> publisher_;
};

/// Waits until the writer of @p dds_topic in @p context has matched a reader. Together with the
/// reader's own match this makes a one-shot event observable: reliable samples written from
/// then on reach the reader (before, a volatile reader may miss them).
bool writer_matched(core::Context& context, const std::string& dds_topic) {
  return eventually([&] {
    eprosima::fastdds::dds::DataWriter* writer = context.publisher().lookup_datawriter(dds_topic);
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    return writer != nullptr && writer->get_publication_matched_status(status) == ReturnCode_t::RETCODE_OK &&
           status.current_count > 0;
  });
}

/// A node on its own participant, observed from a tool participant through its services and
/// transition_event, as ddcctl would.
struct ObservedFaultyNode {
  ObservedFaultyNode(const std::string& name, bool throw_on_configure, core::CallbackReturn on_error_result)
      : context(core::Context::create()),
        node(core::make_node<FaultyNode>(context, core::NodeOptions{name, {}}, throw_on_configure, on_error_result)),
        tool(core::Context::create()),
        events(tool, name + "/transition_event", core::qos::kEvent),
        node_name(name) {}
  bool events_observable() {
    return eventually([&] { return events.matched() == 1; }) &&
           writer_matched(*context, core::dds_topic_name(node_name + "/transition_event"));
  }
  srv::ChangeState_Response change_state(std::uint8_t transition_id) {
    srv::ChangeState_Request request;
    request.transition().id(transition_id);
    return call<srv::ChangeState_Request, srv::ChangeState_Response>(tool, node_name + "/change_state", request);
  }
  /// The transition events once @p count have arrived (fewer after 10 s).
  std::vector<ddc_msgs::msg::TransitionEvent> wait_events(std::size_t count) {
    eventually([&] { return events.samples().size() >= count; });
    return events.samples();
  }

  std::shared_ptr<core::Context> context;
  std::shared_ptr<FaultyNode> node;
  std::shared_ptr<core::Context> tool;
  Collector<ddc_msgs::msg::TransitionEvent> events;
  std::string node_name;
};

void expect_event(const ddc_msgs::msg::TransitionEvent& e, std::uint8_t id, const std::string& label,
                  const std::string& start, const std::string& goal, const std::string& reason) {
  EXPECT_EQ(e.transition().id(), id) << label;
  EXPECT_EQ(e.transition().label(), label);
  EXPECT_EQ(e.start_state().label(), start) << label;
  EXPECT_EQ(e.goal_state().label(), goal) << label;
  EXPECT_EQ(e.reason(), reason) << label;
}

TEST(RuntimeInProcess, ThrowingCallbackIsReportedAndOnErrorSuccessLeavesTheNodeUnconfigured) {
  ddc::test::use_loopback_domain(164);
  ObservedFaultyNode n("throws", true, core::CallbackReturn::Success);
  ASSERT_TRUE(n.events_observable()) << "transition_event not matched both ways within 10 s";

  const auto reply = n.change_state(1);  // configure
  EXPECT_FALSE(reply.success());
  EXPECT_EQ(reply.reason(), FaultyNode::kConfigureError) << "the exception text is the reason";
  EXPECT_EQ(reply.current_state().label(), "unconfigured");
  EXPECT_EQ(remote_state(n.tool, "throws"), "unconfigured");
  EXPECT_EQ(n.node->errors_.load(), 1);
  EXPECT_EQ(n.node->error_previous_.load(), core::State::Unconfigured);

  const auto e = n.wait_events(3);
  ASSERT_EQ(e.size(), 3u);
  expect_event(e[0], 1, "configure", "unconfigured", "configuring", "");
  expect_event(e[1], core::transition_id::kOnConfigureError, "transition_error", "configuring", "errorprocessing",
               FaultyNode::kConfigureError);
  expect_event(e[2], core::transition_id::kOnErrorSuccess, "transition_success", "errorprocessing", "unconfigured", "");
}

TEST(RuntimeInProcess, ThrowingCallbackWithFailingOnErrorFinalizesTheNode) {
  ddc::test::use_loopback_domain(165);
  ObservedFaultyNode n("doomed", true, core::CallbackReturn::Failure);
  ASSERT_TRUE(n.events_observable()) << "transition_event not matched both ways within 10 s";

  const auto reply = n.change_state(1);  // configure
  EXPECT_FALSE(reply.success());
  EXPECT_EQ(reply.reason(), std::string(FaultyNode::kConfigureError) + "; on_error: " + FaultyNode::kOnErrorReason);
  EXPECT_EQ(reply.current_state().label(), "finalized");
  EXPECT_EQ(remote_state(n.tool, "doomed"), "finalized");

  const auto e = n.wait_events(3);
  ASSERT_EQ(e.size(), 3u);
  expect_event(e[1], core::transition_id::kOnConfigureError, "transition_error", "configuring", "errorprocessing",
               FaultyNode::kConfigureError);
  expect_event(e[2], core::transition_id::kOnErrorFailure, "transition_failure", "errorprocessing", "finalized",
               FaultyNode::kOnErrorReason);

  const auto again = n.change_state(1);
  EXPECT_FALSE(again.success());
  EXPECT_EQ(again.reason(), "cannot 'configure' from 'finalized'");
  EXPECT_EQ(again.current_state().label(), "finalized");
  EXPECT_EQ(n.node->errors_.load(), 1) << "finalized is terminal: no further transition ran";
}

TEST(RuntimeInProcess, RaisedErrorWhileActiveRunsOnErrorAndEndsUnconfigured) {
  ddc::test::use_loopback_domain(166);
  ObservedFaultyNode n("raiser", false, core::CallbackReturn::Success);
  ASSERT_TRUE(n.events_observable()) << "transition_event not matched both ways within 10 s";
  EXPECT_FALSE(n.node->raise_error("too early").accepted) << "only inactive or active nodes can raise an error";
  ASSERT_TRUE(n.change_state(1).success());  // configure
  ASSERT_TRUE(n.change_state(3).success());  // activate
  ASSERT_EQ(remote_state(n.tool, "raiser"), "active");
  EXPECT_TRUE(n.node->publish());

  const std::string fault = "motor temperature 95 C > 90 C";
  const core::TransitionResult result = n.node->raise_error(fault);
  EXPECT_TRUE(result.accepted);
  EXPECT_EQ(result.state, core::State::Unconfigured);
  EXPECT_EQ(result.reason, fault);
  EXPECT_EQ(n.node->error_previous_.load(), core::State::Active);
  EXPECT_EQ(remote_state(n.tool, "raiser"), "unconfigured");
  EXPECT_FALSE(n.node->publish()) << "the lifecycle publisher is gated again";

  const auto e = n.wait_events(6);  // configure, success, activate, success, then the error path
  ASSERT_EQ(e.size(), 6u);
  expect_event(e[4], core::transition_id::kRaiseError, "raise_error", "active", "errorprocessing", fault);
  expect_event(e[5], core::transition_id::kOnErrorSuccess, "transition_success", "errorprocessing", "unconfigured", "");

  // Recovered: it can be configured again through the service.
  EXPECT_TRUE(n.change_state(1).success());
  EXPECT_EQ(remote_state(n.tool, "raiser"), "inactive");
}

TEST(RuntimeInProcess, ParameterChangesArePublishedOnParameterEvents) {
  ddc::test::use_loopback_domain(155);
  auto tool = core::Context::create();
  Collector<rcl_interfaces::msg::ParameterEvent> events(tool, "parameter_events", core::qos::kEvent);
  auto node = make_test_node(core::Context::create(), "params");
  ASSERT_TRUE(eventually([&] { return events.matched() == 1; }));
  // Repeated until one event arrives: the node's writer may match our reader after we matched it.
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(node->parameters().set({{"gain", std::int64_t{7}}}).successful);
    std::this_thread::sleep_for(10ms);
    for (const auto& e : events.samples()) {
      if (!e.changed_parameters().empty()) return true;
    }
    return false;
  }));
  for (const auto& e : events.samples()) {
    if (e.changed_parameters().empty()) continue;
    EXPECT_EQ(e.node(), "/params");
    ASSERT_EQ(e.changed_parameters().size(), 1u);
    EXPECT_EQ(e.changed_parameters()[0].name(), "gain");
    EXPECT_EQ(e.changed_parameters()[0].value().integer_value(), 7);
  }
}

TEST(RuntimeInProcess, OutOfRangeSetIsRejectedAtomically) {
  ddc::test::use_loopback_domain(156);
  auto node = make_test_node(core::Context::create(), "atomic");
  auto tool = core::Context::create();
  srv::SetParametersAtomically_Request set;
  set.parameters({core::to_msg(core::Parameter{"gain", std::int64_t{5}}),
                  core::to_msg(core::Parameter{"use_sim_time", true})});
  const auto reply =
      call<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(tool, "atomic/set_parameters_atomically", set);
  EXPECT_FALSE(reply.result().successful());
  EXPECT_NE(reply.result().reason().find("use_sim_time"), std::string::npos) << reply.result().reason();
  EXPECT_EQ(remote_gain(tool, "atomic"), 1) << "nothing of a rejected batch is applied";
}

TEST(RuntimeInProcess, LargeLatchedModelReachesALateJoiningReader) {
  ddc::test::use_loopback_domain(159);
  constexpr std::size_t kModelBytes = 1 << 20;  // far beyond one UDP datagram: fragmented
  core::Publisher<ddc_msgs::msg::TrainerModel> model(core::Context::create(), "rt/trainer/model", core::qos::kLatched);
  ddc_msgs::msg::TrainerModel m;
  m.version(3);
  m.model().resize(kModelBytes);
  for (std::size_t i = 0; i < kModelBytes; ++i) m.model()[i] = static_cast<uint8_t>(i * 7);
  ASSERT_TRUE(model.publish(m));
  // The reader starts after the sample was written: transient-local delivers it anyway.
  Collector<ddc_msgs::msg::TrainerModel> late(core::Context::create(), "trainer/model", core::qos::kLatched);
  ASSERT_TRUE(eventually([&] { return !late.samples().empty(); }, 20s)) << "no model within 20 s";
  const auto received = late.samples().front();
  EXPECT_EQ(received.version(), 3u);
  EXPECT_EQ(received.model(), m.model());
}

TEST(RuntimeInProcess, DiagnosticsCarryTheNodeStatusAndLifecycleState) {
  ddc::test::use_loopback_domain(160);
  Collector<diagnostic_msgs::msg::DiagnosticArray> diagnostics(core::Context::create(), "diagnostics", core::qos::kEvent);
  auto node = make_test_node(core::Context::create(), "diag");
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  node->set_diagnostic(core::DiagnosticLevel::Warn, "motor hot", {{"temperature_c", "81"}});
  // Published on change and again at 1 Hz, so it arrives even if the first one raced discovery.
  auto matches = [](const diagnostic_msgs::msg::DiagnosticArray& a) {
    if (a.status().size() != 1) return false;
    const auto& s = a.status()[0];
    std::map<std::string, std::string> values;
    for (const auto& kv : s.values()) values[kv.key()] = kv.value();
    return s.name() == "diag" && s.level() == 1 && s.message() == "motor hot" && values["temperature_c"] == "81" &&
           values["state"] == "inactive";
  };
  EXPECT_TRUE(eventually([&] {
    const auto samples = diagnostics.samples();
    return std::any_of(samples.begin(), samples.end(), matches);
  })) << "no matching diagnostics within 10 s";
}

/// Counts callbacks and records whether two of them ever ran at the same time.
class SerialisationProbe : public core::Node {
 public:
  SerialisationProbe(std::shared_ptr<core::Context> c, core::NodeOptions o, core::Dispatch dispatch)
      : Node(std::move(c), std::move(o)) {
    subscription_ = create_subscription<ddc_msgs::msg::Counter>(
        "probe", core::qos::kCommand.with_depth(1000), [this](const ddc_msgs::msg::Counter&) { enter(received_); }, dispatch);
    timer_ = create_wall_timer(1ms, [this] { enter(ticks_); });
  }
  std::atomic<int> received_{0};
  std::atomic<int> ticks_{0};
  std::atomic<bool> overlapped_{false};
  std::shared_ptr<core::Subscription<ddc_msgs::msg::Counter>> subscription_;

 private:
  void enter(std::atomic<int>& counter) {
    if (inside_.exchange(true)) overlapped_ = true;
    std::this_thread::sleep_for(200us);  // widen the window an overlap would need
    ++counter;
    inside_ = false;
  }
  std::atomic<bool> inside_{false};
  std::shared_ptr<core::Timer> timer_;
};

TEST(RuntimeInProcess, InlineDispatchStaysSerialisedWithTheNodeTimers) {
  ddc::test::use_loopback_domain(161);
  auto node = core::make_node<SerialisationProbe>(core::Context::create(), core::NodeOptions{"probe", {}},
                                                  core::Dispatch::InlineWhenIdle);
  core::Publisher<ddc_msgs::msg::Counter> publisher(core::Context::create(), "rt/probe", core::qos::kCommand.with_depth(1000));
  ASSERT_TRUE(eventually([&] { return publisher.matched_subscriptions() == 1; }));
  constexpr int kSamples = 300;
  ddc_msgs::msg::Counter m;
  for (int i = 0; i < kSamples; ++i) {
    m.count(static_cast<std::uint64_t>(i));
    ASSERT_TRUE(publisher.publish(m));
    std::this_thread::sleep_for(100us);
  }
  ASSERT_TRUE(eventually([&] { return node->received_ == kSamples; })) << node->received_ << " of " << kSamples;
  EXPECT_GT(node->ticks_, 0);
  EXPECT_FALSE(node->overlapped_) << "a subscription callback ran at the same time as a timer";
}

TEST(RuntimeInProcess, NamesMapAsRos2Does) {
  EXPECT_EQ(core::dds_topic_name(core::resolve_name("vehicle/state", "n")), "rt/vehicle/state");
  EXPECT_EQ(core::dds_topic_name(core::resolve_name("/vehicle/state", "n")), "rt/vehicle/state");
  EXPECT_EQ(core::dds_topic_name(core::resolve_name("~/counter", "talker")), "rt/talker/counter");
  EXPECT_EQ(core::dds_request_topic("talker/get_state"), "rq/talker/get_stateRequest");
  EXPECT_EQ(core::dds_reply_topic("talker/get_state"), "rr/talker/get_stateReply");
  EXPECT_EQ(core::ros_name_of("rq/talker/get_stateRequest").name, "talker/get_state");
  EXPECT_EQ(core::ros_name_of("rr/talker/get_stateReply").kind, core::TopicKind::Reply);
  EXPECT_THROW(core::resolve_name("a//b", "n"), core::NameError);
  EXPECT_THROW(core::validate_node_name("9lives"), core::NameError);
  EXPECT_THROW(core::validate_node_name("bad name"), core::NameError);
}

TEST(RuntimeInProcess, QosXmlProfilesAgreeWithTheConstants) {
  ddc::test::use_loopback_domain(157);
  auto* factory = eprosima::fastdds::dds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(DDC_QOS_PROFILES), ReturnCode_t::RETCODE_OK) << DDC_QOS_PROFILES;
  auto context = core::Context::create();
  const auto type = core::type_support<ddc_msgs::msg::Counter>();
  for (const core::QosProfile& p : {core::qos::kSensor, core::qos::kCommand, core::qos::kEvent, core::qos::kService,
                                    core::qos::kLatched, core::qos::kClock}) {
    eprosima::fastdds::dds::DataWriterQos xml_writer;
    ASSERT_EQ(context->publisher().get_datawriter_qos_from_profile(std::string(p.name) + "_writer", xml_writer),
              ReturnCode_t::RETCODE_OK)
        << p.name;
    const auto code_writer = context->writer_qos(p, type);
    EXPECT_EQ(xml_writer.reliability().kind, code_writer.reliability().kind) << p.name;
    EXPECT_EQ(xml_writer.durability().kind, code_writer.durability().kind) << p.name;
    EXPECT_EQ(xml_writer.history().kind, code_writer.history().kind) << p.name;
    EXPECT_EQ(xml_writer.history().depth, code_writer.history().depth) << p.name;
    eprosima::fastdds::dds::DataReaderQos xml_reader;
    ASSERT_EQ(context->subscriber().get_datareader_qos_from_profile(std::string(p.name) + "_reader", xml_reader),
              ReturnCode_t::RETCODE_OK)
        << p.name;
    const auto code_reader = context->reader_qos(p, type);
    EXPECT_EQ(xml_reader.reliability().kind, code_reader.reliability().kind) << p.name;
    EXPECT_EQ(xml_reader.durability().kind, code_reader.durability().kind) << p.name;
    EXPECT_EQ(xml_reader.history().depth, code_reader.history().depth) << p.name;
  }
}

TEST(RuntimeInProcess, HistoryMemoryIsPreallocatedOnlyForSmallBoundedTypes) {
  using eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  using eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  // Unbounded: fastddsgen's maximum is a guess (MBs for these), preallocating it made node
  // creation zero about a GB.
  EXPECT_EQ(core::history_memory_policy(core::type_support<rcl_interfaces::msg::ParameterEvent>()),
            DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(core::history_memory_policy(core::type_support<diagnostic_msgs::msg::DiagnosticArray>()),
            DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(core::history_memory_policy(core::type_support<ddc_msgs::msg::TrainerModel>()),
            DYNAMIC_REUSABLE_MEMORY_MODE);
  // Bounded and small: exact maximum, allocation-free writes, data-sharing possible.
  EXPECT_EQ(core::history_memory_policy(core::type_support<rosgraph_msgs::msg::Clock>()),
            PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_EQ(core::history_memory_policy(core::type_support<srv::GetState_Request>()),
            PREALLOCATED_WITH_REALLOC_MEMORY_MODE);

  // The entities a node really creates carry the policy.
  ddc::test::use_loopback_domain(163);
  auto context = core::Context::create();
  auto node = make_test_node(context, "memory", {{{"use_sim_time", true}, "test"}});
  auto writer_policy = [&](const std::string& topic) {
    const eprosima::fastdds::dds::DataWriter* w = context->publisher().lookup_datawriter(topic);
    EXPECT_NE(w, nullptr) << topic;
    return w == nullptr ? PREALLOCATED_WITH_REALLOC_MEMORY_MODE : w->get_qos().endpoint().history_memory_policy;
  };
  auto reader_policy = [&](const std::string& topic) {
    const eprosima::fastdds::dds::DataReader* r = context->subscriber().lookup_datareader(topic);
    EXPECT_NE(r, nullptr) << topic;
    return r == nullptr ? PREALLOCATED_WITH_REALLOC_MEMORY_MODE : r->get_qos().endpoint().history_memory_policy;
  };
  EXPECT_EQ(writer_policy("rt/parameter_events"), DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(writer_policy("rt/diagnostics"), DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(writer_policy("rr/memory/get_parametersReply"), DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(reader_policy("rq/memory/set_parameters_atomicallyRequest"), DYNAMIC_REUSABLE_MEMORY_MODE);
  EXPECT_EQ(reader_policy("rq/memory/get_stateRequest"), PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_EQ(reader_policy("rt/clock"), PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
}

TEST(RuntimeInProcess, DomainIdComesFromRosDomainId) {
  ddc::test::use_loopback_domain(158);
  EXPECT_EQ(core::domain_id_from_environment(), 158);
  setenv("ROS_DOMAIN_ID", "abc", 1);
  EXPECT_THROW(core::domain_id_from_environment(), core::DdsError);
  unsetenv("ROS_DOMAIN_ID");
  EXPECT_EQ(core::domain_id_from_environment(), 0);
}

}  // namespace
