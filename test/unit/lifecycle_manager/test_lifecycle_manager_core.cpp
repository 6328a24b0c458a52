// The lifecycle manager's sequencing, bond monitor and run-time parameter record, without DDS:
// a fake driver runs each node's lifecycle state machine and records every call.
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ddc/core/lifecycle.hpp"
#include "ddc/lifecycle_manager/lifecycle_manager_core.hpp"

namespace {

using ddc::core::State;
using ddc::core::Transition;
using namespace ddc::lifecycle_manager;
using namespace std::chrono_literals;

/// Nodes as state machines; `fail` makes one node's given transition fail with a reason.
class FakeDriver : public NodeDriver {
 public:
  explicit FakeDriver(const std::vector<std::string>& names) {
    for (const auto& n : names) states[n] = State::Unconfigured;
  }
  std::optional<State> get_state(const std::string& node, std::string& error) override {
    const auto it = states.find(node);
    if (it == states.end()) {
      error = "no server";
      return std::nullopt;
    }
    return it->second;
  }
  TransitionOutcome change_state(const std::string& node, Transition t) override {
    calls.push_back(node + ":" + std::string(ddc::core::label(t)));
    TransitionOutcome out;
    const auto f = failures.find(node + ":" + std::string(ddc::core::label(t)));
    if (f != failures.end()) {
      out.state = states[node];
      out.reason = f->second;
      return out;
    }
    switch (t) {
      case Transition::Configure: states[node] = State::Inactive; break;
      case Transition::Activate: states[node] = State::Active; break;
      case Transition::Deactivate: states[node] = State::Inactive; break;
      case Transition::Cleanup: states[node] = State::Unconfigured; break;
      default: states[node] = State::Finalized; break;
    }
    out.success = true;
    out.state = states[node];
    return out;
  }
  std::string set_parameters(const std::string& node, const std::vector<ddc::core::Parameter>& p) override {
    calls.push_back(node + ":set_parameters(" + std::to_string(p.size()) + ")");
    return "";
  }
  std::map<std::string, State> states;
  std::map<std::string, std::string> failures;  ///< "node:transition" → reason
  std::vector<std::string> calls;
};

const std::vector<std::string> kNodes = {"a", "b", "c"};

struct Rig {
  FakeDriver driver{kNodes};
  std::vector<std::string> log;
  Sequencer sequencer{kNodes, driver, [this](const std::string& line) { log.push_back(line); }};
};

TEST(Sequencer, StartupConfiguresAllInOrderThenActivatesAllInOrder) {
  Rig rig;
  const CommandResult r = rig.sequencer.run(Command::Startup);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"a:configure", "b:configure", "c:configure", "a:activate",
                                                         "b:activate", "c:activate"}));
  EXPECT_TRUE(rig.sequencer.system_active());
}

TEST(Sequencer, StartupStopsAtTheFailedNodeAndReportsItsNameAndReason) {
  Rig rig;
  rig.driver.failures["b:configure"] = "device /dev/can9 not found";
  const CommandResult r = rig.sequencer.run(Command::Startup);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failed_node, "b");
  EXPECT_NE(r.message.find("'b'"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("configure"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("device /dev/can9 not found"), std::string::npos) << r.message;
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"a:configure", "b:configure"}));
  EXPECT_EQ(rig.driver.states["c"], State::Unconfigured);
  EXPECT_FALSE(rig.sequencer.system_active());
}

TEST(Sequencer, StartupAfterAPartialStartupGoesOnFromWhereItStopped) {
  Rig rig;
  rig.driver.failures["c:activate"] = "not yet";
  EXPECT_FALSE(rig.sequencer.run(Command::Startup).success);
  rig.driver.failures.clear();
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.run(Command::Startup).success);
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"c:activate"}));
}

TEST(Sequencer, PauseDeactivatesInReverseOrderAndResumeActivatesInOrder) {
  Rig rig;
  ASSERT_TRUE(rig.sequencer.run(Command::Startup).success);
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.run(Command::Pause).success);
  EXPECT_FALSE(rig.sequencer.system_active());
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"c:deactivate", "b:deactivate", "a:deactivate"}));
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.run(Command::Resume).success);
  EXPECT_TRUE(rig.sequencer.system_active());
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"a:activate", "b:activate", "c:activate"}));
}

TEST(Sequencer, ResetDeactivatesThenCleansUpInReverseOrder) {
  Rig rig;
  ASSERT_TRUE(rig.sequencer.run(Command::Startup).success);
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.run(Command::Reset).success);
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"c:deactivate", "b:deactivate", "a:deactivate", "c:cleanup",
                                                         "b:cleanup", "a:cleanup"}));
  for (const auto& n : kNodes) EXPECT_EQ(rig.driver.states[n], State::Unconfigured) << n;
}

TEST(Sequencer, ShutdownDeactivatesCleansUpAndShutsDownInReverseOrder) {
  Rig rig;
  ASSERT_TRUE(rig.sequencer.run(Command::Startup).success);
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.run(Command::Shutdown).success);
  EXPECT_EQ(rig.driver.calls,
            (std::vector<std::string>{"c:deactivate", "b:deactivate", "a:deactivate", "c:cleanup", "b:cleanup", "a:cleanup",
                                      "c:shutdown", "b:shutdown", "a:shutdown"}));
  for (const auto& n : kNodes) EXPECT_EQ(rig.driver.states[n], State::Finalized) << n;
}

TEST(Sequencer, ShutdownGoesOnPastAFailedNodeAndReportsIt) {
  Rig rig;
  ASSERT_TRUE(rig.sequencer.run(Command::Startup).success);
  rig.driver.failures["b:deactivate"] = "stuck";
  const CommandResult r = rig.sequencer.run(Command::Shutdown);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failed_node, "b");
  EXPECT_NE(r.message.find("stuck"), std::string::npos) << r.message;
  EXPECT_EQ(rig.driver.states["a"], State::Finalized);
  EXPECT_EQ(rig.driver.states["c"], State::Finalized);
}

TEST(Sequencer, AnUnreachableNodeFailsWithTheReason) {
  FakeDriver driver({"a"});
  Sequencer sequencer({"a", "ghost"}, driver, [](const std::string&) {});
  const CommandResult r = sequencer.run(Command::Startup);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failed_node, "ghost");
  EXPECT_NE(r.message.find("no server"), std::string::npos) << r.message;
}

TEST(Sequencer, BringToActiveConfiguresAndActivatesOneNode) {
  Rig rig;
  EXPECT_TRUE(rig.sequencer.bring_to("b", State::Active).success);
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"b:configure", "b:activate"}));
  rig.driver.calls.clear();
  EXPECT_TRUE(rig.sequencer.bring_to("c", State::Inactive).success);
  EXPECT_EQ(rig.driver.calls, (std::vector<std::string>{"c:configure"}));
}

TEST(Sequencer, LogsOneLinePerAction) {
  Rig rig;
  rig.sequencer.run(Command::Startup);
  int configures = 0;
  for (const auto& line : rig.log) configures += line == "configure a" || line == "configure b" || line == "configure c";
  EXPECT_EQ(configures, 3);
}

TEST(Command, UnknownIdIsRejected) {
  EXPECT_EQ(command_from_id(4), Command::Shutdown);
  EXPECT_THROW(command_from_id(5), std::invalid_argument);
}

constexpr std::uint8_t kActive = 3;
constexpr std::uint8_t kInactive = 2;

TEST(BondMonitor, ASilentNodeIsReportedOnceAfterTheTimeout) {
  BondMonitor bonds({"a", "b"}, 1s);
  const auto t0 = BondMonitor::Clock::time_point{} + 100s;
  bonds.on_heartbeat("a", 11, 100, kActive, t0);
  bonds.on_heartbeat("b", 22, 200, kActive, t0);
  bonds.on_heartbeat("b", 22, 200, kActive, t0 + 900ms);
  EXPECT_TRUE(bonds.check(t0 + 900ms).empty());
  const auto events = bonds.check(t0 + 1500ms);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, BondMonitor::Event::Kind::Silent);
  EXPECT_EQ(events[0].node, "a");
  EXPECT_FALSE(bonds.alive("a"));
  EXPECT_TRUE(bonds.check(t0 + 1600ms).empty());
}

TEST(BondMonitor, ANewIncarnationIsARespawnWithTheOldState) {
  BondMonitor bonds({"a"}, 1s);
  const auto t0 = BondMonitor::Clock::time_point{} + 100s;
  bonds.on_heartbeat("/a", 11, 100, kInactive, t0);
  bonds.check(t0 + 2s);
  const auto events = bonds.on_heartbeat("a", 12, 101, 1, t0 + 3s);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, BondMonitor::Event::Kind::Respawned);
  EXPECT_EQ(events[0].last_state, State::Inactive);
  EXPECT_EQ(events[0].pid, 101u);
  EXPECT_TRUE(bonds.alive("a"));
}

TEST(BondMonitor, AFastRespawnWithoutASilenceIsStillARespawn) {
  BondMonitor bonds({"a"}, 10s);
  const auto t0 = BondMonitor::Clock::time_point{} + 100s;
  bonds.on_heartbeat("a", 11, 100, kActive, t0);
  const auto events = bonds.on_heartbeat("a", 12, 101, 1, t0 + 200ms);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, BondMonitor::Event::Kind::Respawned);
  EXPECT_EQ(events[0].last_state, State::Active);
}

TEST(BondMonitor, TheSameIncarnationAfterASilenceIsBackNotRespawned) {
  BondMonitor bonds({"a"}, 1s);
  const auto t0 = BondMonitor::Clock::time_point{} + 100s;
  bonds.on_heartbeat("a", 11, 100, kActive, t0);
  ASSERT_EQ(bonds.check(t0 + 2s).size(), 1u);
  const auto events = bonds.on_heartbeat("a", 11, 100, kActive, t0 + 3s);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, BondMonitor::Event::Kind::Back);
}

TEST(BondMonitor, ZeroTimeoutNeverReportsSilenceAndUnwatchedNodesAreIgnored) {
  BondMonitor bonds({"a"}, 0s);
  const auto t0 = BondMonitor::Clock::time_point{} + 100s;
  bonds.on_heartbeat("a", 11, 100, kActive, t0);
  EXPECT_TRUE(bonds.check(t0 + 1h).empty());
  EXPECT_TRUE(bonds.on_heartbeat("other", 5, 1, kActive, t0).empty());
  EXPECT_TRUE(bonds.on_heartbeat("other", 6, 1, kActive, t0).empty());
}

TEST(RuntimeParameters, KeepsTheLatestValueOfEveryChangedParameterPerNode) {
  RuntimeParameters p;
  p.on_changed("/a", {{"rate_hz", 5.0}, {"prefix", std::string("x")}});
  p.on_changed("a", {{"rate_hz", 7.0}});
  p.on_changed("b", {{"rate_hz", 1.0}});
  const auto a = p.of("a");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].name, "prefix");
  EXPECT_EQ(std::get<std::string>(a[0].value), "x");
  EXPECT_EQ(a[1].name, "rate_hz");
  EXPECT_EQ(std::get<double>(a[1].value), 7.0);
  EXPECT_TRUE(p.of("c").empty());
}

}  // namespace
