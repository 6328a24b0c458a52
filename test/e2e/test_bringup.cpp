// The stack as a user brings it up: `ddc_launch bringup/sim.launch.yaml real_time_factor:=10`
// (every node its own process, the lifecycle manager bringing them up), driven from outside by
// ddc_stack_experiment and ddcctl only through topics, parameters and services. Assertions are
// on sim-time values, process ids and parameter values; wall time only bounds the waits.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddc/control/metrics.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/stack_experiment/stack_client.hpp"
#include "adapter_test_util.hpp"
#include "launched_stack.hpp"
#include "process.hpp"

namespace ddc::bringup_test {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using stack_experiment::StackClient;
using test::eventually;
using test::Scratch;

// Domains 21–22 are this file's.
constexpr int kProtocolDomain = 21;
constexpr int kRespawnDomain = 22;
constexpr double kRealTimeFactor = 10.0;
#ifndef DDC_SANITIZED
#define DDC_SANITIZED 0  // set by test/e2e/CMakeLists.txt in a DDC_SANITIZE build
#endif
// A sanitizer build runs our code far slower (the best DDC's step: 0.4 ms, about 100 ms under
// ASan at -O1). At factor 10 a 0.2 s control tick has 20 ms of wall time, so the stack itself
// reports the run spoiled ("stack problem: 29 of 100 control ticks"); the protocol runs at
// factor 1 there, with its wall-time bounds (training included) raised to match.
constexpr double kProtocolRealTimeFactor = DDC_SANITIZED ? 1.0 : kRealTimeFactor;
constexpr int kProtocolWaitS = DDC_SANITIZED ? 300 : 60;
constexpr auto kProtocolRunBound = DDC_SANITIZED ? 1000s : 300s;
constexpr double kContactDeg = 12.0;   // plant.yaml pedal.contact_deg: an ankle below it is off the pedal
constexpr auto kBringUp = 60s;         // bounds only: a loaded 2-core machine starts slowly

bool alive(pid_t pid) { return kill(pid, 0) == 0; }

using e2e::Bonds;
using e2e::LaunchedStack;
const std::vector<std::string>& kNodes = e2e::kStackNodes;

// --- the protocol on the launched stack ------------------------------------------------------------

// The design's topics (docs/architecture.md) that a running sim stack must show.
const std::vector<std::string> kDesignTopics = {
    "vehicle/state",    "musashi/joint_command", "musashi/joint_state", "musashi/muscle_command",
    "musashi/muscle_state", "controller/target", "controller/status",   "trainer/model",
    "trainer/progress", "recorder/status",       "clock",               "diagnostics",
    "bond",             "parameter_events"};

// The protocol shortened as the issue asks (60 s of exploration, 20 s runs at 5 km/h) on the
// launched stack, for PID1 and the best DDC. Bounds, from the frames the stack recorded:
// PID1 reaches and holds ±20 % within 10 s (in-process 3.2 s; the stack measured 3.4–5.3 s);
// the best DDC holds ±30 % within 10 s — its limit cycle on the stack sits at the ±20 % edge at
// 5 km/h (T_conv(20 %) 5.0 s in a 40 s run, 16.9 s in a 20 s one, measured), so a ±20 % bound
// would test the noise, not the loop.
constexpr double kRunS = 20.0;
constexpr double kTargetKmh = 5.0;
constexpr double kSettleBoundS = 10.0;

/// T_conv(band) of a run from its <run>_frames.csv.
std::optional<double> t_conv_of(const fs::path& frames, double band) {
  std::vector<double> t, v;
  std::ifstream in(frames);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string a, b;
    std::getline(row, a, ',');
    std::getline(row, b, ',');
    t.push_back(std::stod(a));
    v.push_back(std::stod(b));
  }
  if (t.empty()) return std::nullopt;
  return control::t_conv(t, v, kTargetKmh, band);
}

/// The WARN and ERROR lines of a launcher's output (its nodes' logs), for a failure message.
std::string warnings_and_errors(const std::string& output) {
  std::istringstream lines(output);
  std::string kept;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("] [WARN] ") != std::string::npos || line.find("] [ERROR] ") != std::string::npos) kept += line + "\n";
  }
  return kept;
}

TEST(Bringup, SimLaunchRunsTheProtocolAndShowsEveryTopic) {
  Scratch scratch("ddc_bringup_protocol");
  LaunchedStack stack(kProtocolDomain, fs::path(scratch.str()), kProtocolRealTimeFactor);
  const fs::path out = fs::path(scratch.str()) / "out";
  const test::Finished experiment =
      test::run(DDC_STACK_EXPERIMENT_BINARY,
                {"--out", out.string(), "--exploration-s", "60", "--run-s", std::to_string(kRunS), "--targets",
                 std::to_string(kTargetKmh), "--controllers", "pid1,ddc_best", "--no-plots", "--timeout", std::to_string(kProtocolWaitS)},
                kProtocolRunBound);
  ASSERT_EQ(experiment.exit_code, 0) << experiment.output << "\nlauncher:\n" << stack.output();
  std::cout << experiment.output;

  const YAML::Node rows = YAML::LoadFile((out / "results.json").string())["runs"];
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["controller"].as<std::string>(), "pid1");
  EXPECT_EQ(rows[1]["controller"].as<std::string>(), "ddc_best");
  const auto pid1 = t_conv_of(out / "pid1_5kmh_frames.csv", 0.2);
  ASSERT_TRUE(pid1) << "PID1 never held ±20 % on the stack";
  EXPECT_LE(*pid1, kSettleBoundS);
  const auto ddc = t_conv_of(out / "ddc_best_5kmh_frames.csv", 0.3);
  ASSERT_TRUE(ddc) << "the best DDC never held ±30 % on the stack; the stack's warnings and errors:\n"
                   << warnings_and_errors(stack.output());
  EXPECT_LE(*ddc, kSettleBoundS);
  // The in-process twin ran too, with the same seeds.
  EXPECT_TRUE(fs::exists(out / "in_process/best/results.json"));

  const test::Finished topics = test::run(DDCCTL_BINARY, {"topic", "list"}, 60s);
  ASSERT_EQ(topics.exit_code, 0) << topics.output;
  std::vector<std::string> listed;
  std::istringstream lines(topics.output);
  for (std::string line; std::getline(lines, line);) listed.push_back(line);
  for (const std::string& t : kDesignTopics) {
    EXPECT_NE(std::find(listed.begin(), listed.end(), t), listed.end()) << t << " missing from:\n" << topics.output;
  }

  const test::Finished launcher = stack.stop();
  EXPECT_EQ(launcher.exit_code, 0) << launcher.output;
  // One log file per node in the run's log directory.
  std::vector<std::string> logs;
  for (const auto& run : fs::directory_iterator(fs::path(scratch.str()) / "log")) {
    if (!run.is_directory() || run.is_symlink()) continue;
    for (const auto& f : fs::directory_iterator(run.path())) logs.push_back(f.path().filename().string());
  }
  for (const std::string& node : kNodes) {
    EXPECT_NE(std::find(logs.begin(), logs.end(), node + ".log"), logs.end()) << "no " << node << ".log";
  }
}

// --- kill -9 and the manager's restore ------------------------------------------------------------

/// Kills @p node's process with SIGKILL (its pid from its heartbeat) and waits for the respawned
/// one to be active again; returns the new pid.
pid_t kill_and_wait_for_respawn(const std::string& node, Bonds& bonds, StackClient& client) {
  const auto before = bonds.of(node);
  EXPECT_TRUE(before) << "no heartbeat of " << node;
  if (!before) return -1;
  const auto old_pid = static_cast<pid_t>(before->pid());
  EXPECT_EQ(kill(old_pid, SIGKILL), 0) << node << " pid " << old_pid;
  EXPECT_TRUE(eventually([&] { return !alive(old_pid); }, 10s)) << node << " pid " << old_pid << " survived SIGKILL";
  std::optional<ddc_msgs::msg::Heartbeat> after;
  EXPECT_TRUE(eventually([&] {
    after = bonds.of(node);
    return after && after->incarnation() != before->incarnation();
  }, kBringUp)) << node << " was not respawned";
  if (!after) return -1;
  EXPECT_NE(static_cast<pid_t>(after->pid()), old_pid);
  EXPECT_TRUE(eventually([&] {
    try {
      return client.get_state(node) == core::State::Active;
    } catch (const stack_experiment::StackError&) {
      return false;
    }
  }, kBringUp)) << "the lifecycle manager did not bring the respawned " << node << " back to active";
  return static_cast<pid_t>(after->pid());
}

double as_double(const core::ParameterValue& v) { return std::get<double>(v); }

TEST(Bringup, KilledNodesAreRespawnedAndRestoredWithTheirRunTimeParameters) {
  Scratch scratch("ddc_bringup_respawn");
  LaunchedStack stack(kRespawnDomain, fs::path(scratch.str()), kRealTimeFactor);
  auto context = e2e::probe_context(kRespawnDomain, "bringup_probe");
  Bonds bonds(context);
  StackClient client(context, kNodes, 10s);
  ASSERT_NO_THROW(client.wait_all_active(kBringUp)) << stack.output();

  // Run-time values the parameter files do not have.
  client.set_parameters("controller", {{"target_kmh", 6.0}, {"mode", std::string("pid1")}});
  client.set_parameters("muscle_actuator_adapter", {{"max_rate_dps", 55.0}});
  client.trigger("controller/rearm");
  const double armed_at = *client.sim_time_s();
  ASSERT_TRUE(eventually([&] {
    for (const auto& f : client.frames(armed_at, 1e9)) {
      if (f.ankle_deg > kContactDeg + 3.0) return true;
    }
    return false;
  }, kBringUp)) << "pid1 never pressed the pedal";

  // The controller dies pressing: the pedal is released while it is gone (the muscle adapter's
  // deadman, then the respawned controller, disarmed), and it comes back active with its
  // run-time mode and target, but not armed.
  const double killed_at = *client.sim_time_s();
  const pid_t controller_pid = kill_and_wait_for_respawn("controller", bonds, client);
  ASSERT_GT(controller_pid, 0);
  EXPECT_EQ(std::get<std::string>(client.get_parameter("controller", "mode")), "pid1");
  EXPECT_DOUBLE_EQ(as_double(client.get_parameter("controller", "target_kmh")), 6.0);
  const double back_at = *client.sim_time_s();
  ASSERT_NO_THROW(client.wait_sim_time(back_at + 2.0, 10s));
  bool released = false;
  for (const auto& f : client.frames(killed_at, 1e9)) released = released || f.ankle_deg < kContactDeg;
  EXPECT_TRUE(released) << "the ankle stayed on the pedal after the controller died";
  for (const auto& f : client.frames(back_at + 1.0, 1e9)) {
    EXPECT_LT(f.ankle_deg, kContactDeg) << "pressed at sim time " << f.time_s << " without a re-arm";
  }
  // The newest diagnostic may still be the dead incarnation's until the new one reports.
  EXPECT_TRUE(eventually([&] { return client.diagnostic_value("controller", "armed") == "false"; }, 10s))
      << "the respawned controller is armed (armed = " << client.diagnostic_value("controller", "armed") << ")";

  // The muscle adapter dies: the controller (re-armed, pressing) sees joint_state go stale and
  // releases; the adapter comes back with its run-time max_rate_dps. The re-arm is refused
  // until the respawned controller has fresh data (its subscriptions match after discovery).
  ASSERT_TRUE(eventually([&] {
    try {
      client.trigger("controller/rearm");
      return true;
    } catch (const stack_experiment::StackError&) {
      return false;
    }
  }, kBringUp)) << "the respawned controller never accepted a re-arm";
  const double rearmed_at = *client.sim_time_s();
  ASSERT_TRUE(eventually([&] {
    for (const auto& f : client.frames(rearmed_at, 1e9)) {
      if (f.ankle_deg > kContactDeg + 3.0) return true;
    }
    return false;
  }, kBringUp)) << "pid1 did not press again after the re-arm";
  const pid_t adapter_pid = kill_and_wait_for_respawn("muscle_actuator_adapter", bonds, client);
  ASSERT_GT(adapter_pid, 0);
  EXPECT_DOUBLE_EQ(as_double(client.get_parameter("muscle_actuator_adapter", "max_rate_dps")), 55.0);
  ASSERT_TRUE(eventually([&] { return client.diagnostic_value("controller", "armed") == "false"; }, 10s))
      << "the controller did not disarm when joint_state stopped";

  const test::Finished launcher = stack.stop();
  EXPECT_EQ(launcher.exit_code, 0) << launcher.output;
  // What the launcher and the manager said about it (for the reader of the test log).
  std::istringstream said(launcher.output);
  for (std::string line; std::getline(said, line);) {
    if (line.find("respawn") != std::string::npos || line.find("restor") != std::string::npos ||
        line.find("exited") != std::string::npos || line.find("silent") != std::string::npos) {
      std::cout << line << "\n";
    }
  }
  EXPECT_FALSE(alive(controller_pid)) << "the respawned controller outlived the launcher";
  EXPECT_FALSE(alive(adapter_pid)) << "the respawned muscle adapter outlived the launcher";
}

}  // namespace
}  // namespace ddc::bringup_test
