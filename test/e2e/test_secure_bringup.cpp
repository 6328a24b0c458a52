// The stack with DDS-Security, as a user brings it up (issue 15): scripts/make_security.sh, then
// `ddc_launch bringup/sim_secure.launch.yaml security:=KEYS`. With security on the PID loop closes
// through encrypted topics, and three intruders publishing musashi/joint_command — no
// certificate, a certificate of another CA, and the operator's valid certificate, whose grant
// does not include the topic (once as issued, once with a grant it forged with its own CA) — reach
// neither the muscle adapter (its `commands` counter stays put) nor the ankle. The same plain
// intruder on the stack without security does reach both, so the first test shows the
// protection, not a broken network. ddcctl with the operator identity lists topics and sets
// parameters; without one it sees nothing. Sim time; wall time only bounds the waits.
#include <gtest/gtest.h>

#include <sys/types.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/stack_experiment/stack_client.hpp"
#include "adapter_test_util.hpp"
#include "launched_stack.hpp"
#include "process.hpp"

namespace ddc::secure_bringup_test {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using stack_experiment::StackClient;
using test::eventually;
using test::Scratch;

// Domains 30–31 are this file's (can_port 7000 + domain).
constexpr int kSecureDomain = 30;
constexpr int kPlainDomain = 31;
#ifndef DDC_SANITIZED
#define DDC_SANITIZED 0  // set by test/e2e/CMakeLists.txt in a DDC_SANITIZE build
#endif
// Below sim.launch.yaml's 10: encrypted topics on a loaded 2-core machine. Under a sanitizer
// (Fast DDS's crypto and our code several times slower) at 5 the commands reach the muscle
// adapter late enough ("joint command older than the timeout") that PID1 never settled in the
// TSan run; there the stack runs at 1, as test_bringup's protocol does.
constexpr double kRealTimeFactor = DDC_SANITIZED ? 1.0 : 5.0;
constexpr double kContactDeg = 12.0;  // plant.yaml pedal.contact_deg: an ankle below it is off the pedal
constexpr double kRogueDeg = 40.0;    // what the intruders command: well onto the pedal
constexpr double kTargetKmh = 5.0;
constexpr auto kBringUp = 60s;        // bounds only: a loaded 2-core machine starts slowly
constexpr auto kLoopBound = DDC_SANITIZED ? 600s : 180s;  // PID1 settles in ~5 sim s; bound: load 40
constexpr auto kRogueWall = 8s;       // each intruder publishes this long (40 s of sim time at 5)
// ddcctl's discovery window: a new secure participant authenticates with every node (a PKI-DH
// handshake each) before their endpoints reach it; under TSan 10 s listed only some of them.
constexpr const char* kDdcctlSpinS = DDC_SANITIZED ? "40" : "10";

const std::vector<std::string>& kNodes = e2e::kStackNodes;
using e2e::LaunchedStack;
using e2e::source_path;

/// A keystore from scripts/make_security.sh in @p dir.
void make_keystore(const fs::path& dir) {
  const test::Finished made = test::run("/bin/bash", {source_path("scripts/make_security.sh"), "--out", dir.string(), "--days", "30"}, 120s);
  ASSERT_EQ(made.exit_code, 0) << made.output;
}

std::shared_ptr<core::Context> context_with(int domain, const std::string& name, std::optional<security::Enclave> enclave) {
  core::ContextOptions o;
  o.domain_id = domain;
  o.name = name;
  o.security = std::move(enclave);
  o.security_from_environment = false;
  return core::Context::create(o);
}

long adapter_commands(const StackClient& client) {
  const std::string v = client.diagnostic_value("muscle_actuator_adapter", "commands");
  return v.empty() ? -1 : std::stol(v);
}

/// Publishes kRogueDeg joint commands at 50 Hz wall for @p duration (unstamped: the adapter takes
/// them as sent now).
void publish_rogue_commands(const std::shared_ptr<core::Context>& rogue, std::chrono::milliseconds duration) {
  core::Publisher<ddc_msgs::msg::JointCommand> pub(rogue, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand);
  ddc_msgs::msg::JointCommand command;
  command.names({"ankle_pitch"});
  command.position_deg({kRogueDeg});
  const auto end = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < end) {
    pub.publish(command);
    std::this_thread::sleep_for(20ms);
  }
}

double max_ankle(const StackClient& client, double from_s) {
  double m = -1e9;
  for (const auto& f : client.frames(from_s, 1e9)) m = std::max(m, f.ankle_deg);
  return m;
}

/// For failure messages: what the operator saw since @p from_s.
std::string summary(const StackClient& client, double from_s) {
  const auto frames = client.frames(from_s, 1e9);
  std::ostringstream s;
  s << frames.size() << " frames since sim " << from_s << " s (now " << client.sim_time_s().value_or(-1) << " s)";
  if (!frames.empty()) {
    const auto& f = frames.back();
    s << "; last: speed " << f.speed_kmh << " km/h, ankle " << f.ankle_deg << " deg, command " << f.command_deg << " deg";
  }
  s << "; controller armed=" << client.diagnostic_value("controller", "armed")
    << ", adapter commands=" << client.diagnostic_value("muscle_actuator_adapter", "commands");
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// The operator's certificate and key with a grant to publish everything, signed by another
/// CA (@p forger's) and with that CA as its permissions CA: consistent in itself, so its own
/// participant starts, but no node of the stack trusts the grant.
security::Enclave forged_operator(const fs::path& keys, const fs::path& forger, const fs::path& dir) {
  fs::create_directories(dir / "enclaves/ddcctl");
  const security::Enclave real = security::enclave_in(keys, "ddcctl");
  const security::Enclave forged = security::enclave_in(dir, "ddcctl");
  for (auto member : {&security::Enclave::identity_ca, &security::Enclave::certificate, &security::Enclave::private_key,
                      &security::Enclave::governance}) {
    fs::copy_file(real.*member, forged.*member, fs::copy_options::overwrite_existing);
  }
  fs::copy_file(forger / "public/ca.cert.pem", forged.permissions_ca, fs::copy_options::overwrite_existing);
  std::ifstream in(real.permissions.parent_path() / "permissions.xml");
  std::stringstream xml;
  xml << in.rdbuf();
  const fs::path grant = dir / "forged_permissions.xml";
  std::ofstream(grant) << std::regex_replace(xml.str(), std::regex("<topic>rq/\\*</topic>"), "<topic>*</topic>");
  // The governance stays the stack's (signed by its CA): re-sign it by the forger too, so that
  // the forged participant's own check passes.
  const fs::path governance_xml = keys / "governance.xml";
  for (const auto& [in_file, out_file] : {std::pair{grant, forged.permissions}, std::pair{governance_xml, forged.governance}}) {
    const test::Finished signed_ = test::run("/usr/bin/openssl",
        {"smime", "-sign", "-text", "-in", in_file.string(), "-out", out_file.string(), "-signer",
         (forger / "public/ca.cert.pem").string(), "-inkey", (forger / "private/ca.key.pem").string()}, 60s);
    EXPECT_EQ(signed_.exit_code, 0) << signed_.output;
  }
  return forged;
}

TEST(SecureBringup, ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter) {
  Scratch scratch("ddc_secure_bringup");
  const fs::path dir(scratch.str());
  make_keystore(dir / "keys");
  make_keystore(dir / "other_ca");
  // Unicast-only discovery (config/dds/udp_loopback_unicast.xml says why): with the default
  // multicast + unicast discovery, Fast DDS 2.9.1 left a pair of secure participants that were
  // discovered at the same moment unauthenticated in most runs.
  // Under a sanitizer the handshakes of nine secure participants took longer than the manager's
  // default 30 s per node in the whole TSan run (plant_sim/get_state not found): 120 s there.
  LaunchedStack stack(kSecureDomain, dir, kRealTimeFactor,
                      {"security:=" + (dir / "keys").string(),
                       std::string("startup_timeout_s:=") + (DDC_SANITIZED ? "120.0" : "30.0")},
                      "bringup/sim_secure.launch.yaml", DDC_UDP_UNICAST_PROFILE);

  // The test drives the stack as the operator. Seen on this 2-core machine at load 35–45: a
  // participant that authenticated with some nodes never completed the PKI-DH handshake with
  // others (Fast DDS 2.9.1 gives up after its handshake resends); a new participant does. So a
  // few operator participants in turn, each with a bound.
  std::shared_ptr<core::Context> operator_context;
  std::unique_ptr<StackClient> operator_client;
  std::string not_active;
  for (int attempt = 0; attempt < 3 && !operator_client; ++attempt) {
    operator_context = context_with(kSecureDomain, "ddcctl", security::enclave_in(dir / "keys", "ddcctl"));
    auto candidate = std::make_unique<StackClient>(operator_context, kNodes, 10s);
    try {
      candidate->wait_all_active(kBringUp);
      operator_client = std::move(candidate);
    } catch (const stack_experiment::StackError& e) {
      not_active += std::string(e.what()) + "; ";
      std::cout << "operator participant " << attempt << ": " << e.what() << "\n";
    }
  }
  ASSERT_TRUE(operator_client) << not_active << "\n" << stack.output();
  StackClient& client = *operator_client;
  EXPECT_TRUE(eventually([&] { return !client.diagnostic_value("controller", "security.expires").empty(); }, 30s))
      << "the controller's diagnostics do not report its identity's expiry";

  // The PID loop closes over the encrypted topics: 5 km/h reached and held within ±20 %.
  client.set_parameters("controller", {{"mode", std::string("pid1")}, {"target_kmh", kTargetKmh}});
  // The re-arm is refused until the controller has fresh data (its subscriptions match once
  // the PKI-DH handshakes between the nodes are done).
  ASSERT_TRUE(eventually([&] {
    try {
      client.trigger("controller/rearm");
      return true;
    } catch (const stack_experiment::StackError&) {
      std::this_thread::sleep_for(500ms);
      return false;
    }
  }, kBringUp)) << "the controller never accepted a re-arm; controller: " << client.diagnostics_text("controller")
                 << "\nvehicle_can_adapter: " << client.diagnostics_text("vehicle_can_adapter")
                 << "\nplant_sim: " << client.diagnostics_text("plant_sim") << "\n" << stack.output();
  const double armed_at = *client.sim_time_s();
  // A stale-data fault (this loaded machine stalls processes for seconds) releases the pedal
  // and latches until a re-arm; re-arm then, as an operator would, and count from there.
  double counting_from = armed_at;
  auto last_rearm = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually([&] {
    if (client.diagnostic_value("controller", "armed") == "false" &&
        std::chrono::steady_clock::now() - last_rearm > 3s) {
      last_rearm = std::chrono::steady_clock::now();
      try {
        client.trigger("controller/rearm");
        counting_from = *client.sim_time_s();
      } catch (const stack_experiment::StackError&) {
      }
      return false;
    }
    const auto frames = client.frames(counting_from, 1e9);
    int inside = 0;
    for (const auto& f : frames) inside = std::abs(f.speed_kmh - kTargetKmh) < 0.2 * kTargetKmh ? inside + 1 : 0;
    return inside >= 100;  // 2 s of sim time at 50 Hz in a row
  }, kLoopBound)) << "pid1 did not bring the car to " << kTargetKmh << " km/h on the secure stack; "
                 << summary(client, armed_at) << "\n" << stack.output();

  // Intruders: the controller is deactivated (it sends nothing), so any command the adapter
  // counts comes from one of them.
  client.trigger("controller/e_stop");
  client.change_state("controller", core::Transition::Deactivate);
  const double quiet_at = *client.sim_time_s();
  ASSERT_NO_THROW(client.wait_sim_time(quiet_at + 5.0, 10s));
  ASSERT_TRUE(eventually([&] { return max_ankle(client, *client.sim_time_s() - 1.0) < kContactDeg; }, 30s))
      << "the ankle did not leave the pedal after the e-stop";
  std::this_thread::sleep_for(2s);  // the adapter's 1 Hz diagnostics catch up
  const long commands_before = adapter_commands(client);
  ASSERT_GE(commands_before, 0) << "no `commands` in the muscle adapter's diagnostics";
  const double rogues_from = *client.sim_time_s();

  {
    SCOPED_TRACE("no certificate");
    publish_rogue_commands(context_with(kSecureDomain, "rogue_plain", std::nullopt), kRogueWall);
  }
  {
    SCOPED_TRACE("a certificate of another CA, with that CA's grant for joint_command");
    publish_rogue_commands(context_with(kSecureDomain, "controller", security::enclave_in(dir / "other_ca", "controller")),
                           kRogueWall);
  }
  {
    SCOPED_TRACE("the operator's valid certificate: its grant has no joint_command, so no writer");
    auto operator_rogue = context_with(kSecureDomain, "ddcctl", security::enclave_in(dir / "keys", "ddcctl"));
    try {
      publish_rogue_commands(operator_rogue, kRogueWall);
      ADD_FAILURE() << "the operator identity created a musashi/joint_command writer";
    } catch (const core::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find("does not grant enclave 'ddcctl'"), std::string::npos) << e.what();
    }
  }
  {
    SCOPED_TRACE("the operator's valid certificate with a grant it forged with its own CA");
    const security::Enclave forged = forged_operator(dir / "keys", dir / "other_ca", dir / "forged");
    publish_rogue_commands(context_with(kSecureDomain, "ddcctl", forged), kRogueWall);
  }
  std::this_thread::sleep_for(2s);
  EXPECT_EQ(adapter_commands(client), commands_before) << "an intruder's joint command reached the muscle adapter";
  EXPECT_LT(max_ankle(client, rogues_from), kContactDeg) << "an intruder moved the ankle onto the pedal";
  EXPECT_EQ(client.get_state("muscle_actuator_adapter"), core::State::Active);

  // ddcctl: the operator identity sees the graph and sets parameters; without one, nothing.
  // Each ddcctl is a new participant that must first authenticate with every node (a PKI-DH
  // handshake each): generous spin time and timeout, and a few tries on a loaded machine.
  const std::string keys = (dir / "keys").string();
  const std::vector<std::string> wanted = {"musashi/joint_command", "musashi/muscle_command", "vehicle/state", "clock",
                                           "diagnostics"};
  std::string last_listing;
  const auto lists_all = [&] {
    const test::Finished topics = test::run(DDCCTL_BINARY, {"--security", keys, "--spin-time", kDdcctlSpinS, "topic", "list"}, 120s);
    last_listing = topics.output;
    const auto listed = lines_of(topics.output);
    return topics.exit_code == 0 && std::all_of(wanted.begin(), wanted.end(), [&](const std::string& t) {
             return std::find(listed.begin(), listed.end(), t) != listed.end();
           });
  };
  bool listed_all = false;
  for (int attempt = 0; attempt < 3 && !listed_all; ++attempt) listed_all = lists_all();
  EXPECT_TRUE(listed_all) << "ddcctl --security did not list " << ::testing::PrintToString(wanted) << ":\n" << last_listing;
  const test::Finished set = test::run(DDCCTL_BINARY,
      {"--security", keys, "--timeout", "60", "param", "set", "controller", "target_kmh", "4.5"}, 120s);
  EXPECT_EQ(set.exit_code, 0) << set.output;
  EXPECT_DOUBLE_EQ(std::get<double>(client.get_parameter("controller", "target_kmh")), 4.5);
  const test::Finished blind = test::run(DDCCTL_BINARY, {"--spin-time", "10", "topic", "list"}, 60s);
  EXPECT_EQ(blind.exit_code, 0) << blind.output;
  EXPECT_TRUE(lines_of(blind.output).empty()) << "ddcctl without an identity saw:\n" << blind.output;
  const test::Finished refused = test::run(DDCCTL_BINARY, {"--timeout", "15", "param", "set", "controller", "target_kmh", "3.0"}, 60s);
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_DOUBLE_EQ(std::get<double>(client.get_parameter("controller", "target_kmh")), 4.5);

  // Every node exits cleanly. The launcher's own exit status is not asserted here: its
  // participant, like the test's (above), sometimes never completes the handshake with a node on
  // this loaded machine, and it then stops that node with SIGTERM (a clean shutdown too, but
  // reported as "shutdown with errors").
  const test::Finished launcher = stack.stop();
  EXPECT_FALSE(launcher.timed_out) << launcher.output;
  for (const std::string& node : kNodes) {
    EXPECT_TRUE(std::regex_search(launcher.output, std::regex("exited " + node + " pid [0-9]+: exit code 0")))
        << node << " did not exit cleanly:\n" << launcher.output;
  }
  std::istringstream said(launcher.output);
  for (std::string line; std::getline(said, line);) {
    if (line.find("lifecycle shutdown of") != std::string::npos) std::cout << line << "\n";
  }
}

TEST(SecureBringup, WithoutSecurityTheSameIntruderReachesTheMuscleAdapter) {
  Scratch scratch("ddc_plain_intruder");
  const fs::path dir(scratch.str());
  LaunchedStack stack(kPlainDomain, dir, kRealTimeFactor);
  auto probe = context_with(kPlainDomain, "plain_probe", std::nullopt);
  StackClient client(probe, kNodes, 10s);
  ASSERT_NO_THROW(client.wait_all_active(kBringUp)) << stack.output();
  client.change_state("controller", core::Transition::Deactivate);
  std::this_thread::sleep_for(2s);
  const long commands_before = adapter_commands(client);
  ASSERT_GE(commands_before, 0) << "no `commands` in the muscle adapter's diagnostics";
  const double from = *client.sim_time_s();
  publish_rogue_commands(context_with(kPlainDomain, "rogue_plain", std::nullopt), kRogueWall);
  std::this_thread::sleep_for(2s);
  EXPECT_GT(adapter_commands(client), commands_before) << "the plain intruder's commands did not reach the adapter";
  EXPECT_GT(max_ankle(client, from), kContactDeg) << "the plain intruder did not move the ankle onto the pedal";
  const test::Finished launcher = stack.stop();
  EXPECT_EQ(launcher.exit_code, 0) << launcher.output;
}

}  // namespace
}  // namespace ddc::secure_bringup_test
