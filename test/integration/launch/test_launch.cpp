// ddc_launch end to end with the example talker (loopback DDS, domains 100..114, one per test).
// Processes are followed by pid (from launch.log), never by name; waits are bounded.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using ddc::test::ChildProcess;

const std::string kLaunch = DDC_LAUNCH_PATH;
const std::string kData = DDC_LAUNCH_DATA;
constexpr auto kStartBound = 20s;   // processes up, nodes active
constexpr auto kExitBound = 30s;    // the whole ordered shutdown
constexpr auto kGoneBound = 15s;    // children gone after the launcher was killed

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds bound) {
  const auto deadline = std::chrono::steady_clock::now() + bound;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(20ms);
  }
  return true;
}

/// Every pid launch.log reports for `label` ("started LABEL pid N" / "respawned LABEL pid N").
std::vector<pid_t> pids_of(const std::string& launch_log, const std::string& label) {
  std::vector<pid_t> pids;
  const std::regex re("(started|respawned) " + label + " pid ([0-9]+)");
  for (std::sregex_iterator it(launch_log.begin(), launch_log.end(), re), end; it != end; ++it) {
    pids.push_back(static_cast<pid_t>(std::stol((*it)[2])));
  }
  return pids;
}

/// True once @p pid no longer exists (reaping it if it is our child: the test process is a
/// subreaper in the kill -9 test).
bool gone(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == pid) return true;
  return ::kill(pid, 0) != 0 && errno == ESRCH;
}

class Launch : public ::testing::Test {
 protected:
  void use_domain(int domain) { ddc::test::use_loopback_domain(domain); }

  std::string log_dir() const { return log_dir_.string(); }
  std::string launch_log() const { return read_file(log_dir() + "/launch.log"); }
  std::string node_log(const std::string& label) const { return read_file(log_dir() + "/" + label + ".log"); }

  std::unique_ptr<ChildProcess> start(const std::string& file, std::vector<std::string> args = {}) {
    std::vector<std::string> argv = {kData + "/" + file, "--log-dir", log_dir()};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<ChildProcess>(kLaunch, argv);
  }

  /// Waits until launch.log says @p label started and its log contains @p text.
  void wait_for_node_line(const std::string& label, const std::string& text) {
    ASSERT_TRUE(wait_until([&] { return node_log(label).find(text) != std::string::npos; }, kStartBound))
        << label << " never logged '" << text << "' within " << kStartBound.count() << " s; launch.log:\n"
        << launch_log();
  }

  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(log_dir_, ec);
  }

  std::filesystem::path log_dir_ = std::filesystem::temp_directory_path() /
                                   ("ddc_launch_test_" + std::to_string(::getpid()));
};

TEST_F(Launch, DryRunPrintsTheResolvedSetAndChecksEveryNodesParameters) {
  use_domain(100);
  const auto r = ddc::test::run(kLaunch, {kData + "/talkers.launch.yaml", "--dry-run", "rate:=7"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rate := 7  (default: 5.0)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::string(DDC_TALKER_PATH) + " --name talker_a -p rate_hz:=7 --activate"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("params file: " + kData + "/talker_b.params.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("parameters checked against the declarations of 2 node(s): ok"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(log_dir_)) << "a dry run starts nothing";
}

TEST_F(Launch, DryRunRejectsAnOutOfRangeParameterNamingTheNode) {
  use_domain(100);
  const auto r = ddc::test::run(kLaunch, {kData + "/talkers.launch.yaml", "--dry-run", "rate:=5000"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("talkers.launch.yaml:15:5: node 'talker_a' (ddc_example_talker): talker_a: rate_hz = 5000"),
            std::string::npos)
      << r.output;
}

TEST_F(Launch, ListPrintsNameExecAndContainerOfEachNode) {
  const auto r = ddc::test::run(kLaunch, {kData + "/talkers.launch.yaml", "--list"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output,
            "NAME      EXEC                CONTAINER\n"
            "talker_a  ddc_example_talker  -\n"
            "talker_b  ddc_example_talker  -\n");
}

TEST_F(Launch, PrefixesScreenOutputAndWritesOneLogFilePerNode) {
  use_domain(101);
  auto launcher = start("talkers.launch.yaml");
  wait_for_node_line("talker_a", "activating -> active");
  wait_for_node_line("talker_b", "up on ROS_DOMAIN_ID 101");
  launcher->signal(SIGINT);
  const auto r = launcher->wait(kExitBound);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[talker_a] [INFO]"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("[talker_b] "), std::string::npos) << "talker_b has output: log\n" << r.output;
  EXPECT_NE(node_log("talker_b").find("[talker_b]: shuttingdown -> finalized"), std::string::npos) << node_log("talker_b");
  EXPECT_NE(launch_log().find("launch file: " + kData + "/talkers.launch.yaml"), std::string::npos);
}

TEST_F(Launch, SigintDrivesEveryNodeDownInReverseOrderAndLeavesNothing) {
  use_domain(102);
  auto launcher = start("talkers.launch.yaml");
  wait_for_node_line("talker_a", "activating -> active");
  wait_for_node_line("talker_b", "up on ROS_DOMAIN_ID 102");
  const std::vector<pid_t> pids = {pids_of(launch_log(), "talker_a").at(0), pids_of(launch_log(), "talker_b").at(0)};
  launcher->signal(SIGINT);
  const auto r = launcher->wait(kExitBound);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string a = node_log("talker_a");
  const auto deactivate = a.find("deactivating -> inactive");
  const auto cleanup = a.find("cleaningup -> unconfigured");
  const auto shutdown = a.find("shuttingdown -> finalized");
  ASSERT_NE(deactivate, std::string::npos) << a;
  ASSERT_NE(cleanup, std::string::npos) << a;
  ASSERT_NE(shutdown, std::string::npos) << a;
  EXPECT_LT(deactivate, cleanup);
  EXPECT_LT(cleanup, shutdown);
  const std::string log = launch_log();
  EXPECT_LT(log.find("finalized talker_b"), log.find("finalized talker_a")) << "reverse order of start\n" << log;
  EXPECT_NE(log.find("done: clean shutdown"), std::string::npos) << log;
  for (pid_t pid : pids) EXPECT_TRUE(gone(pid)) << "pid " << pid << " still exists";
}

TEST_F(Launch, RespawnsAChildKilledWithSigkill) {
  use_domain(103);
  auto launcher = start("talkers.launch.yaml", {"respawn_b:=true"});
  wait_for_node_line("talker_b", "up on ROS_DOMAIN_ID 103");
  const pid_t first = pids_of(launch_log(), "talker_b").at(0);
  ASSERT_EQ(::kill(first, SIGKILL), 0);
  ASSERT_TRUE(wait_until([&] { return pids_of(launch_log(), "talker_b").size() >= 2; }, kStartBound)) << launch_log();
  const pid_t second = pids_of(launch_log(), "talker_b").at(1);
  EXPECT_NE(second, first);
  EXPECT_EQ(::kill(second, 0), 0) << "the respawned talker_b runs";
  const std::string log = launch_log();
  EXPECT_NE(log.find("exited talker_b pid " + std::to_string(first) + ": killed by signal 9"), std::string::npos) << log;
  EXPECT_NE(log.find("respawning talker_b in 0.2"), std::string::npos) << log;
  // The respawned node is up (its log file is appended to) and the launch still shuts down cleanly.
  ASSERT_TRUE(wait_until([&] {
    const std::string b = node_log("talker_b");
    return b.find("up on ROS_DOMAIN_ID 103") != b.rfind("up on ROS_DOMAIN_ID 103");
  }, kStartBound)) << node_log("talker_b");
  launcher->signal(SIGINT);
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(gone(second));
}

TEST_F(Launch, KillingTheLauncherWithSigkillTakesEveryChildDown) {
  use_domain(104);
  // Orphans come to this process instead of init, so that gone() can reap them: a zombie
  // would still answer kill(pid, 0).
  ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
  auto launcher = start("talkers.launch.yaml");
  wait_for_node_line("talker_a", "activating -> active");
  wait_for_node_line("talker_b", "up on ROS_DOMAIN_ID 104");
  const std::vector<pid_t> pids = {pids_of(launch_log(), "talker_a").at(0), pids_of(launch_log(), "talker_b").at(0)};
  for (pid_t pid : pids) ASSERT_EQ(::kill(pid, 0), 0);
  launcher->signal(SIGKILL);
  launcher->wait(kExitBound);
  for (pid_t pid : pids) {
    EXPECT_TRUE(wait_until([&] { return gone(pid); }, kGoneBound))
        << "child pid " << pid << " outlived the launcher by " << kGoneBound.count() << " s";
  }
}

TEST_F(Launch, MissingExecutableIsAnErrorBeforeAnythingStarts) {
  use_domain(105);
  auto launcher = start("missing_exec.launch.yaml");
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing_exec.launch.yaml:7:11: unknown executable 'no_such_talker'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(log_dir_ / "launch.log")) << "nothing may start";
}

TEST_F(Launch, BadParameterFileIsNamedByTheDryRun) {
  use_domain(106);
  const auto r = ddc::test::run(kLaunch, {kData + "/bad_params.launch.yaml", "--dry-run"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("bad_params.launch.yaml:8:5: node 'talker_b'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("malformed.params.yaml:"), std::string::npos) << r.output;
}

TEST_F(Launch, BadParameterFileStopsTheRunAndLeavesNothing) {
  use_domain(107);
  auto launcher = start("bad_params.launch.yaml");
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string log = launch_log();
  EXPECT_NE(log.find("talker_b failed (exit code 2) and does not respawn"), std::string::npos) << log;
  EXPECT_NE(node_log("talker_b").find("malformed.params.yaml"), std::string::npos) << node_log("talker_b");
  for (const char* label : {"talker_a", "talker_b"}) {
    for (pid_t pid : pids_of(log, label)) EXPECT_TRUE(gone(pid)) << label << " pid " << pid << " still exists";
  }
}

TEST_F(Launch, UnknownParameterIsNamedByTheDryRun) {
  use_domain(108);
  const auto r = ddc::test::run(kLaunch, {kData + "/unknown_param.launch.yaml", "--dry-run"});
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown_param.launch.yaml:4:5: node 'talker_a'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("parameter 'rate_hzz' is not declared by node 'talker_a'"), std::string::npos) << r.output;
}

TEST_F(Launch, NodeThatFailsConfigureStopsTheRunAndLeavesNothing) {
  use_domain(109);
  auto launcher = start("fails_configure.launch.yaml");
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string log = launch_log();
  EXPECT_NE(log.find("talker_bad failed (exit code 1) and does not respawn"), std::string::npos) << log;
  EXPECT_NE(node_log("talker_bad").find("configure at start failed: name 'not a topic!'"), std::string::npos)
      << node_log("talker_bad");
  EXPECT_NE(log.find("finalized talker_ok"), std::string::npos) << "the healthy node is still shut down in order\n" << log;
  for (const char* label : {"talker_ok", "talker_bad"}) {
    for (pid_t pid : pids_of(log, label)) EXPECT_TRUE(gone(pid)) << label << " pid " << pid << " still exists";
  }
}

TEST_F(Launch, DiscoveryServerStartsFirstAndStopsLast) {
  if (!std::filesystem::exists("/usr/bin/fast-discovery-server")) {
    GTEST_SKIP() << "fast-discovery-server (Debian fastdds-tools) is not installed";
  }
  use_domain(110);
  // A port of this test's own, so that a discovery server another test or user runs is not used.
  auto launcher = start("discovery_server.launch.yaml", {"ds_port:=11910"});
  wait_for_node_line("talker_a", "activating -> active");
  const pid_t server = pids_of(launch_log(), "discovery_server").at(0);
  launcher->signal(SIGINT);
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::string log = launch_log();
  EXPECT_LT(log.find("started discovery_server"), log.find("started talker_a")) << log;
  // The launcher reached talker_a's lifecycle services through the server, and stopped the
  // server only after talker_a had exited.
  EXPECT_NE(log.find("env: ROS_DISCOVERY_SERVER=127.0.0.1:11910"), std::string::npos) << log;
  EXPECT_NE(log.find("finalized talker_a"), std::string::npos) << log;
  EXPECT_LT(log.find("exited talker_a"), log.find("SIGTERM discovery_server")) << log;
  EXPECT_TRUE(gone(server));
}

#ifdef DDC_CONTAINER_PATH
TEST_F(Launch, ContainerIsReloadedAfterItRespawnsAndItsNodesGoDownInReverseOrder) {
  use_domain(111);
  auto launcher = start("container.launch.yaml");
  ASSERT_TRUE(wait_until([&] { return launch_log().find("loaded talker_d") != std::string::npos; }, kStartBound))
      << launch_log();
  const pid_t first = pids_of(launch_log(), "box").at(0);
  ASSERT_EQ(::kill(first, SIGKILL), 0);
  ASSERT_TRUE(wait_until([&] {
    const std::string log = launch_log();
    return log.find("loaded talker_d") != log.rfind("loaded talker_d");
  }, kStartBound)) << "talker_d not loaded again into the respawned container\n" << launch_log();
  const pid_t second = pids_of(launch_log(), "box").at(1);
  EXPECT_NE(second, first);
  launcher->signal(SIGINT);
  const auto r = launcher->wait(kExitBound);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const std::string log = launch_log();
  EXPECT_LT(log.find("finalized talker_d"), log.find("finalized talker_c")) << log;
  EXPECT_TRUE(gone(second));
}

TEST_F(Launch, DryRunChecksComposableNodesThroughTheContainer) {
  use_domain(112);
  const auto ok = ddc::test::run(kLaunch, {kData + "/container.launch.yaml", "--dry-run"});
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("composable node talker_c: plugin ddc::examples::Talker"), std::string::npos) << ok.output;
}
#endif

}  // namespace
