// ddc_container over loopback DDS: two talkers in one process and one participant, each with
// its own lifecycle services and parameters; unload; loads that must fail and load nothing;
// reverse-order shutdown on SIGTERM; --list-plugins / --check-params; ddcctl component.
// Each test has its own ROS_DOMAIN_ID (120–124).
#include <chrono>
#include <csignal>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <gtest/gtest.h>

#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/service.hpp"
#include "process.hpp"

namespace {

namespace core = ddc::core;
namespace srv = ddc_srvs::srv;
using ddc::test::ChildProcess;
using namespace std::chrono_literals;

constexpr auto kCallTimeout = 15s;
constexpr const char* kTalker = "ddc::examples::Talker";

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

/// Names of the other participants on the domain.
class Participants : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    std::lock_guard lock(mutex_);
    const std::string name = info.info.m_participantName.to_string();
    if (info.status == Status::DISCOVERED_PARTICIPANT) names_.insert(name);
    if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) names_.erase(name);
  }
  std::multiset<std::string> names() {
    std::lock_guard lock(mutex_);
    return names_;
  }

 private:
  std::mutex mutex_;
  std::multiset<std::string> names_;
};

class Rig {
 public:
  explicit Rig(int domain_id) {
    ddc::test::use_loopback_domain(domain_id);
    core::ContextOptions options;
    options.name = "test_container";
    options.discovery_listener = &participants_;
    context_ = core::Context::create(options);
  }
  /// Service failures then carry @p child's state and output (a container that never answered).
  void watch(const ChildProcess& child) { child_ = &child; }
  srv::LoadNode_Response load(const std::string& plugin, const std::string& name,
                              std::vector<core::Parameter> parameters = {}, std::vector<std::string> files = {},
                              bool activate = false) {
    core::Client<srv::LoadNode_Request, srv::LoadNode_Response> client(context_, "comp/_container/load_node");
    srv::LoadNode_Request request;
    request.plugin_name(plugin);
    request.node_name(name);
    request.parameter_files(files);
    std::vector<rcl_interfaces::msg::Parameter> msgs;
    for (const auto& p : parameters) msgs.push_back(core::to_msg(p));
    request.parameters(msgs);
    request.activate(activate);
    return explained([&] { return client.call(request, 30s); });
  }
  srv::UnloadNode_Response unload(std::uint64_t id) {
    core::Client<srv::UnloadNode_Request, srv::UnloadNode_Response> client(context_, "comp/_container/unload_node");
    srv::UnloadNode_Request request;
    request.unique_id(id);
    return explained([&] { return client.call(request, 30s); });
  }
  srv::ListNodes_Response list() {
    core::Client<srv::ListNodes_Request, srv::ListNodes_Response> client(context_, "comp/_container/list_nodes");
    return explained([&] { return client.call(srv::ListNodes_Request(), kCallTimeout); });
  }
  std::string state(const std::string& node, std::chrono::seconds timeout = 5s) {
    try {
      core::Client<srv::GetState_Request, srv::GetState_Response> client(context_, node + "/get_state");
      return client.call(srv::GetState_Request(), timeout).current_state().label();
    } catch (const core::ServiceError&) {
      return "";
    }
  }
  core::ParameterValue parameter(const std::string& node, const std::string& name) {
    core::Client<srv::GetParameters_Request, srv::GetParameters_Response> client(context_, node + "/get_parameters");
    srv::GetParameters_Request request;
    request.names({name});
    const auto reply = client.call(request, kCallTimeout);
    if (reply.values().size() != 1) throw std::runtime_error("malformed get_parameters reply");
    return core::from_msg(reply.values()[0]);
  }
  Participants& participants() { return participants_; }

 private:
  template <class Call>
  auto explained(Call call) -> decltype(call()) {
    try {
      return call();
    } catch (const core::ServiceError& e) {
      if (child_ == nullptr) throw;
      throw std::runtime_error(std::string(e.what()) + "\ncontainer " + child_->describe());
    }
  }
  const ChildProcess* child_ = nullptr;
  Participants participants_;  // outlives the participant
  std::shared_ptr<core::Context> context_;
};

ChildProcess container() { return ChildProcess(DDC_CONTAINER_PATH, {"--name", "comp"}); }


TEST(Container, RunsTwoTalkersOnOneParticipantEachWithItsOwnServicesAndParameters) {
  Rig rig(120);
  ChildProcess comp = container();
  rig.watch(comp);
  const auto a = rig.load(kTalker, "talker_a", {{"rate_hz", 5.0}});
  ASSERT_TRUE(a.success()) << a.error_message();
  const auto b = rig.load(kTalker, "talker_b", {{"prefix", std::string("bee")}}, {}, true);
  ASSERT_TRUE(b.success()) << b.error_message();
  EXPECT_EQ(a.full_node_name(), "talker_a");
  EXPECT_NE(a.unique_id(), b.unique_id());

  EXPECT_EQ(rig.state("talker_a"), "unconfigured");
  EXPECT_EQ(rig.state("talker_b"), "active");
  EXPECT_EQ(std::get<double>(rig.parameter("talker_a", "rate_hz")), 5.0);
  EXPECT_EQ(std::get<double>(rig.parameter("talker_b", "rate_hz")), 2.0) << "talker_a's override leaked into talker_b";
  EXPECT_EQ(std::get<std::string>(rig.parameter("talker_b", "prefix")), "bee");

  const auto listed = rig.list();
  ASSERT_EQ(listed.full_node_names().size(), 2u);
  EXPECT_EQ(listed.full_node_names()[0], "talker_a");
  EXPECT_EQ(listed.full_node_names()[1], "talker_b");
  EXPECT_EQ(listed.plugin_names()[1], kTalker);
  EXPECT_EQ(listed.unique_ids()[0], a.unique_id());

  // Container and both nodes share one participant: the only other one on the domain.
  ASSERT_TRUE(wait_until([&] { return rig.participants().names().count("comp") == 1; }, 10000ms))
      << "the container's participant was not discovered within 10 s";
  const auto names = rig.participants().names();
  EXPECT_EQ(names.size(), 1u) << "more than one participant besides the test's own";
  EXPECT_EQ(names.count("comp"), 1u);

  const auto unloaded = rig.unload(a.unique_id());
  EXPECT_TRUE(unloaded.success()) << unloaded.error_message();
  EXPECT_EQ(rig.list().full_node_names(), std::vector<std::string>{"talker_b"});
  EXPECT_EQ(rig.state("talker_a", 2s), "") << "an unloaded node still answers";
  EXPECT_EQ(rig.state("talker_b"), "active");
  EXPECT_FALSE(rig.unload(a.unique_id()).success()) << "an id is unloadable once";
}

TEST(Container, BadLoadsFailWithAClearErrorAndLoadNothing) {
  Rig rig(121);
  ChildProcess comp = container();
  rig.watch(comp);
  const auto plugin = rig.load("ddc::nope::Node", "x");
  EXPECT_FALSE(plugin.success());
  EXPECT_NE(plugin.error_message().find("unknown plugin 'ddc::nope::Node'"), std::string::npos) << plugin.error_message();
  EXPECT_NE(plugin.error_message().find(kTalker), std::string::npos) << "the known plugins are not listed";

  const auto file = rig.load(kTalker, "talker_f", {}, {"/nonexistent/talker.yaml"});
  EXPECT_FALSE(file.success());
  EXPECT_NE(file.error_message().find("/nonexistent/talker.yaml"), std::string::npos) << file.error_message();

  const auto unknown = rig.load(kTalker, "talker_u", {{"no_such_parameter", 1.0}});
  EXPECT_FALSE(unknown.success());
  EXPECT_NE(unknown.error_message().find("no_such_parameter"), std::string::npos) << unknown.error_message();
  EXPECT_NE(unknown.error_message().find("not declared"), std::string::npos) << unknown.error_message();

  const auto range = rig.load(kTalker, "talker_r", {{"rate_hz", 5000.0}});
  EXPECT_FALSE(range.success());
  EXPECT_NE(range.error_message().find("rate_hz"), std::string::npos) << range.error_message();

  EXPECT_TRUE(rig.list().full_node_names().empty());
  EXPECT_EQ(rig.state("talker_u", 2s), "");
  const auto ok = rig.load(kTalker, "talker_u");
  EXPECT_TRUE(ok.success()) << "a failed load must leave the name free: " << ok.error_message();
  const auto twice = rig.load(kTalker, "talker_u");
  EXPECT_FALSE(twice.success());
  EXPECT_NE(twice.error_message().find("already"), std::string::npos) << twice.error_message();
}

TEST(Container, SigtermShutsEveryLoadedNodeDownInReverseLoadOrder) {
  Rig rig(122);
  ChildProcess comp = container();
  rig.watch(comp);
  ASSERT_TRUE(rig.load(kTalker, "talker_a", {}, {}, true).success());
  ASSERT_TRUE(rig.load(kTalker, "talker_b", {}, {}, true).success());
  comp.signal(SIGTERM);
  const auto f = comp.wait(30s);
  EXPECT_EQ(f.exit_code, 0) << f.output;
  const auto a = f.output.find("unloaded talker_a"), b = f.output.find("unloaded talker_b");
  ASSERT_NE(a, std::string::npos) << f.output;
  ASSERT_NE(b, std::string::npos) << f.output;
  EXPECT_LT(b, a) << "talker_b (loaded last) must go first:\n" << f.output;
  EXPECT_NE(f.output.find("[talker_a]: shuttingdown -> finalized"), std::string::npos) << f.output;
}

TEST(Container, ListsPluginsAndChecksParametersWithoutJoiningTheDomain) {
  const auto plugins = ddc::test::run(DDC_CONTAINER_PATH, {"--list-plugins"});
  EXPECT_EQ(plugins.exit_code, 0);
  for (const char* p : {"ddc::controller::ControllerNode", "ddc::vehicle_can_adapter::VehicleCanAdapterNode",
                        "ddc::muscle_actuator_adapter::MuscleActuatorAdapterNode", "ddc::plant_sim::PlantSimNode",
                        "ddc::dataset_recorder::DatasetRecorderNode", "ddc::trainer::TrainerNode",
                        "ddc::lifecycle_manager::LifecycleManagerNode", kTalker}) {
    EXPECT_NE(plugins.output.find(std::string(p) + "\n"), std::string::npos) << p << " missing:\n" << plugins.output;
  }
  EXPECT_EQ(ddc::test::run(DDC_CONTAINER_PATH, {"--check-params", kTalker, "--name", "t", "-p", "rate_hz:=5"}).exit_code, 0);
  const auto bad = ddc::test::run(DDC_CONTAINER_PATH, {"--check-params", kTalker, "-p", "rate_hz:=5000"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("rate_hz"), std::string::npos) << bad.output;
  const auto typo = ddc::test::run(DDC_CONTAINER_PATH, {"--check-params", kTalker, "-p", "rate:=5.0"});
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_NE(typo.output.find("'rate' is not declared"), std::string::npos) << typo.output;
  const auto controller = ddc::test::run(
      DDC_CONTAINER_PATH, {"--check-params", "ddc::controller::ControllerNode", "--params-file",
                           std::string(DDC_CONFIG_DIR) + "/controller.yaml"});
  EXPECT_EQ(controller.exit_code, 0) << controller.output;
  const auto unknown = ddc::test::run(DDC_CONTAINER_PATH, {"--check-params", "ddc::nope::Node"});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("unknown plugin"), std::string::npos) << unknown.output;
}

TEST(Container, DdcctlComponentLoadListUnload) {
  Rig rig(123);
  ChildProcess comp = container();
  rig.watch(comp);
  const auto ddcctl = [](std::vector<std::string> args) { return ddc::test::run(DDC_DDCCTL_PATH, args, 60000ms); };
  const auto load = ddcctl({"component", "load", "comp", kTalker, "--name", "talker_c", "-p", "rate_hz:=4.0", "--activate"});
  ASSERT_EQ(load.exit_code, 0) << load.output;
  EXPECT_NE(load.output.find("Loaded component 1 into 'comp' container node as 'talker_c'"), std::string::npos)
      << load.output;
  EXPECT_EQ(rig.state("talker_c"), "active");
  EXPECT_EQ(std::get<double>(rig.parameter("talker_c", "rate_hz")), 4.0);
  const auto list = ddcctl({"component", "list"});
  EXPECT_EQ(list.exit_code, 0) << list.output;
  EXPECT_NE(list.output.find("comp\n  1  talker_c  (ddc::examples::Talker)"), std::string::npos) << list.output;
  const auto bad = ddcctl({"component", "load", "comp", "ddc::nope::Node"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("unknown plugin"), std::string::npos) << bad.output;
  const auto unload = ddcctl({"component", "unload", "comp", "1"});
  EXPECT_EQ(unload.exit_code, 0) << unload.output;
  EXPECT_TRUE(rig.list().full_node_names().empty());
}

}  // namespace
