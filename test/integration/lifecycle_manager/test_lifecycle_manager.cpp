// lifecycle_manager against talker processes over loopback DDS: startup order, a failed
// configure reported with the node and its reason, manage_nodes, is_active, and the restore of
// a kill -9'd talker (the test plays the launcher that respawns it) with the parameter value
// set at run time before the kill; with DDS-Security, a node reached from a fresh participant.
// Each test has its own ROS_DOMAIN_ID (115–119, 168).
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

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
constexpr auto kUpTimeout = 30s;

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

std::unique_ptr<ChildProcess> talker(const std::string& name, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"--name", name};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<ChildProcess>(DDC_TALKER_PATH, args);
}

std::unique_ptr<ChildProcess> manager(const std::string& node_names, bool autostart, double bond_timeout_s) {
  return std::make_unique<ChildProcess>(
      DDC_LIFECYCLE_MANAGER_PATH,
      std::vector<std::string>{"-p", "node_names:=" + node_names, "-p", std::string("autostart:=") + (autostart ? "true" : "false"),
                               "-p", "bond_timeout_s:=" + std::to_string(bond_timeout_s), "-p", "transition_timeout_s:=10.0"});
}

/// The test's own participant and clients.
class Rig {
 public:
  explicit Rig(int domain_id) {
    ddc::test::use_loopback_domain(domain_id);
    core::ContextOptions options;
    options.name = "test_lifecycle_manager";
    context_ = core::Context::create(options);
  }
  /// The node's lifecycle state label, "" when it does not answer.
  std::string state(const std::string& node) {
    try {
      core::Client<srv::GetState_Request, srv::GetState_Response> client(context_, node + "/get_state");
      return client.call(srv::GetState_Request(), 3s).current_state().label();
    } catch (const core::ServiceError&) {
      return "";
    }
  }
  srv::ManageNodes_Response manage(std::uint8_t command) {
    core::Client<srv::ManageNodes_Request, srv::ManageNodes_Response> client(context_, "lifecycle_manager/manage_nodes");
    srv::ManageNodes_Request request;
    request.command(command);
    return client.call(request, 60s);
  }
  srv::Trigger_Response is_active() {
    core::Client<srv::Trigger_Request, srv::Trigger_Response> client(context_, "lifecycle_manager/is_active");
    return client.call(srv::Trigger_Request(), kCallTimeout);
  }
  bool set_parameter(const std::string& node, const std::string& name, const core::ParameterValue& value) {
    core::Client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response> client(
        context_, node + "/set_parameters_atomically");
    srv::SetParametersAtomically_Request request;
    request.parameters({core::to_msg(core::Parameter{name, value})});
    return client.call(request, kCallTimeout).result().successful();
  }
  std::optional<core::ParameterValue> get_parameter(const std::string& node, const std::string& name) {
    try {
      core::Client<srv::GetParameters_Request, srv::GetParameters_Response> client(context_, node + "/get_parameters");
      srv::GetParameters_Request request;
      request.names({name});
      const auto reply = client.call(request, 3s);
      if (reply.values().size() != 1 || reply.values()[0].type() == 0) return std::nullopt;
      return core::from_msg(reply.values()[0]);
    } catch (const core::ServiceError&) {
      return std::nullopt;
    }
  }
  bool wait_state(const std::string& node, const std::string& label, std::chrono::milliseconds timeout = kUpTimeout) {
    return wait_until([&] { return state(node) == label; }, timeout);
  }

 private:
  std::shared_ptr<core::Context> context_;
};

/// Position of @p text in @p output, npos when absent.
std::size_t at(const std::string& output, const std::string& text) { return output.find(text); }

TEST(LifecycleManager, StartupConfiguresAllInOrderThenActivatesAllInOrder) {
  Rig rig(115);
  auto a = talker("talker_a"), b = talker("talker_b"), c = talker("talker_c");
  auto m = manager("[talker_a, talker_b, talker_c]", true, 2.0);
  ASSERT_TRUE(wait_until([&] { return rig.is_active().success(); }, kUpTimeout))
      << "the managed system did not become active within 30 s; manager output:\n" << m->output();
  for (const char* n : {"talker_a", "talker_b", "talker_c"}) EXPECT_EQ(rig.state(n), "active") << n;
  const std::string out = m->output();
  const std::size_t ca = at(out, "configure talker_a"), cb = at(out, "configure talker_b"),
                    cc = at(out, "configure talker_c"), aa = at(out, "activate talker_a"),
                    ac = at(out, "activate talker_c");
  ASSERT_NE(ca, std::string::npos) << out;
  ASSERT_NE(ac, std::string::npos) << out;
  EXPECT_LT(ca, cb) << out;
  EXPECT_LT(cb, cc) << out;
  EXPECT_LT(cc, aa) << out;
  EXPECT_LT(aa, ac) << out;
}

TEST(LifecycleManager, AFailedConfigureStopsStartupNamingTheNodeAndItsReason) {
  Rig rig(116);
  // An invalid topic name makes talker_b's on_configure throw: configure fails with that reason.
  auto a = talker("talker_a"), b = talker("talker_b", {"-p", "topic:=not a topic!"}), c = talker("talker_c");
  auto m = manager("[talker_a, talker_b, talker_c]", false, 0.0);
  ASSERT_TRUE(rig.wait_state("lifecycle_manager", "unconfigured")) << m->output();
  // Not autostarted: configure the manager by hand, then ask for startup.
  {
    ChildProcess ctl(DDC_DDCCTL_PATH, {"lifecycle", "set", "lifecycle_manager", "configure"});
    ASSERT_EQ(ctl.wait(30s).exit_code, 0) << ctl.output();
  }
  for (const char* n : {"talker_a", "talker_b", "talker_c"}) ASSERT_TRUE(rig.wait_state(n, "unconfigured")) << n;
  const auto reply = rig.manage(srv::ManageNodes_Request_Constants::STARTUP);
  EXPECT_FALSE(reply.success());
  EXPECT_NE(reply.message().find("talker_b"), std::string::npos) << reply.message();
  EXPECT_NE(reply.message().find("configure"), std::string::npos) << reply.message();
  EXPECT_NE(reply.message().find("not a topic!"), std::string::npos) << "the node's reason is missing: " << reply.message();
  EXPECT_EQ(rig.state("talker_a"), "inactive");
  EXPECT_EQ(rig.state("talker_c"), "unconfigured") << "startup went on past the failed node";
  EXPECT_FALSE(rig.is_active().success());
  // The same through the CLI: exit 1 with the node and reason.
  ChildProcess ctl(DDC_DDCCTL_PATH, {"lifecycle-manager", "startup"});
  const auto f = ctl.wait(60s);
  EXPECT_EQ(f.exit_code, 1) << f.output;
  EXPECT_NE(f.output.find("talker_b"), std::string::npos) << f.output;
}

TEST(LifecycleManager, ManageNodesPausesResumesResetsAndShutsDownAndIsActiveFollows) {
  Rig rig(117);
  auto a = talker("talker_a"), b = talker("talker_b");
  auto m = manager("[talker_a, talker_b]", true, 2.0);
  ASSERT_TRUE(wait_until([&] { return rig.is_active().success(); }, kUpTimeout)) << m->output();
  {
    ChildProcess ctl(DDC_DDCCTL_PATH, {"lifecycle-manager", "is-active"});
    const auto f = ctl.wait(30s);
    EXPECT_EQ(f.exit_code, 0) << f.output;
  }
  EXPECT_TRUE(rig.manage(srv::ManageNodes_Request_Constants::PAUSE).success());
  EXPECT_EQ(rig.state("talker_a"), "inactive");
  EXPECT_EQ(rig.state("talker_b"), "inactive");
  EXPECT_FALSE(rig.is_active().success());
  {
    ChildProcess ctl(DDC_DDCCTL_PATH, {"lifecycle-manager", "is-active"});
    const auto f = ctl.wait(30s);
    EXPECT_EQ(f.exit_code, 1) << f.output;
  }
  // resume through `ddcctl service call`, as ROS 2 users call nav2's manager
  {
    ChildProcess ctl(DDC_DDCCTL_PATH,
                     {"service", "call", "lifecycle_manager/manage_nodes", "ddc_srvs/srv/ManageNodes", "command:=2"});
    const auto f = ctl.wait(60s);
    EXPECT_EQ(f.exit_code, 0) << f.output;
  }
  EXPECT_EQ(rig.state("talker_a"), "active");
  EXPECT_EQ(rig.state("talker_b"), "active");
  EXPECT_TRUE(rig.is_active().success());
  EXPECT_TRUE(rig.manage(srv::ManageNodes_Request_Constants::RESET).success());
  EXPECT_EQ(rig.state("talker_a"), "unconfigured");
  EXPECT_EQ(rig.state("talker_b"), "unconfigured");
  EXPECT_TRUE(rig.manage(srv::ManageNodes_Request_Constants::STARTUP).success());
  EXPECT_EQ(rig.state("talker_b"), "active");
  EXPECT_TRUE(rig.manage(srv::ManageNodes_Request_Constants::SHUTDOWN).success());
  // Finalized nodes still answer get_state until their process ends.
  EXPECT_EQ(rig.state("talker_a"), "finalized");
  EXPECT_EQ(rig.state("talker_b"), "finalized");
  EXPECT_FALSE(rig.is_active().success());
}

/// kill -9 of talker_b after a run-time parameter change, then the same executable again.
void restore_after_kill(Rig& rig, double bond_timeout_s, bool wait_for_silence) {
  auto a = talker("talker_a"), b = talker("talker_b");
  auto m = manager("[talker_a, talker_b]", true, bond_timeout_s);
  ASSERT_TRUE(wait_until([&] { return rig.is_active().success(); }, kUpTimeout)) << m->output();
  ASSERT_TRUE(rig.set_parameter("talker_b", "rate_hz", 7.5));
  ASSERT_TRUE(rig.set_parameter("talker_b", "prefix", std::string("restored")));
  // parameter_events travel to the manager asynchronously; give them a moment before the kill.
  std::this_thread::sleep_for(1s);
  const pid_t old_pid = b->pid();
  b->signal(SIGKILL);
  b->wait(10s);
  if (wait_for_silence) {
    ASSERT_TRUE(wait_until([&] { return m->output().find("talker_b: bond broken") != std::string::npos; }, 30s))
        << "no bond-broken report for talker_b within 30 s:\n" << m->output();
    EXPECT_FALSE(rig.is_active().success()) << "a dead node must make the system not active";
  }
  b = talker("talker_b");  // the launcher's respawn: same executable, same arguments
  ASSERT_NE(b->pid(), old_pid);
  ASSERT_TRUE(rig.wait_state("talker_b", "active")) << "talker_b was not brought back to active within 30 s:\n"
                                                      << m->output();
  const auto rate = rig.get_parameter("talker_b", "rate_hz");
  ASSERT_TRUE(rate.has_value());
  EXPECT_EQ(std::get<double>(*rate), 7.5) << "the run-time value was not restored";
  const auto prefix = rig.get_parameter("talker_b", "prefix");
  ASSERT_TRUE(prefix.has_value());
  EXPECT_EQ(std::get<std::string>(*prefix), "restored");
  EXPECT_EQ(rig.state("talker_a"), "active") << "the live node must not be touched";
  EXPECT_TRUE(wait_until([&] { return rig.is_active().success(); }, kUpTimeout)) << m->output();
  EXPECT_NE(m->output().find("talker_b: restored to active"), std::string::npos) << m->output();
}

TEST(LifecycleManager, RestoresAKilledAndRespawnedNodeToActiveWithItsRunTimeParameters) {
  Rig rig(118);
  restore_after_kill(rig, 1.0, true);
}

TEST(LifecycleManager, RestoresANodeRespawnedFasterThanTheBondTimeout) {
  Rig rig(119);
  restore_after_kill(rig, 60.0, false);
}

}  // namespace

namespace {

/// With DDS-Security on, a node whose services the manager has not seen within 10 s is tried
/// again from a fresh participant of the manager's identity (a pair of secure participants
/// whose handshake stalled never matches; a new participant does). Played here by a node that
/// starts 12 s after the manager: the startup completes through the fresh participant, and the
/// manager says so. Domain 168, unicast-only discovery as the secure stack runs.
TEST(LifecycleManager, WithSecurityANodeUnseenForTenSecondsIsReachedFromAFreshParticipant) {
  const std::string keys = "/tmp/ddc_test_lm_secure_" + std::to_string(::getpid());
  std::filesystem::remove_all(keys);
  const ddc::test::Finished made = ddc::test::run("/bin/bash", {DDC_MAKE_SECURITY, "--out", keys, "--days", "30"}, 120s);
  ASSERT_EQ(made.exit_code, 0) << made.output;
  setenv("ROS_DOMAIN_ID", "168", 1);
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", DDC_UDP_UNICAST_PROFILE, 1);
  setenv("ROS_SECURITY_ENABLE", "true", 1);
  setenv("ROS_SECURITY_STRATEGY", "Enforce", 1);
  setenv("ROS_SECURITY_KEYSTORE", keys.c_str(), 1);
  {
    ChildProcess lm(DDC_LIFECYCLE_MANAGER_PATH,
                    {"-p", "node_names:=[trainer]", "-p", "autostart:=true", "-p", "bond_timeout_s:=0.0", "-p",
                     "transition_timeout_s:=60.0"});
    std::this_thread::sleep_for(12s);
    const std::string models = keys + "/models";
    ChildProcess trainer(DDC_TRAINER_PATH, {"--name", "trainer", "--params-file", DDC_TRAINER_PARAMS, "-p",
                                            "model_dir:=" + models});
    EXPECT_TRUE(wait_until([&] { return at(lm.output(), "startup done") != std::string::npos; }, 90s))
        << lm.describe() << "\ntrainer: " << trainer.describe();
    EXPECT_NE(at(lm.output(), "no server for 'trainer/get_state' within 10 s with security on: retrying from a fresh "
                              "participant (1 of 3)"),
              std::string::npos)
        << lm.output();
  }
  for (const char* v : {"ROS_SECURITY_ENABLE", "ROS_SECURITY_STRATEGY", "ROS_SECURITY_KEYSTORE"}) unsetenv(v);
  std::filesystem::remove_all(keys);
}

}  // namespace
