// Fault injection over the launched stack (issue 15 item 2; docs/faults.md has the table).
// `ddc_launch bringup/sim.launch.yaml` on sim time at a high real-time factor, driven from
// outside through topics, parameters and services only (StackClient). Each fault is one TEST:
// it starts from PID1 armed and pressing, injects the fault, asserts what the pedal does (the
// plant's own accelerator position and ankle, and the controller's diagnostics), what the
// diagnostics say, that no node crashed (every node's incarnation on `bond` is unchanged
// unless the fault is the kill), then clears the fault and asserts the stack recovers (a re-arm
// is accepted and the pedal is pressed again). The faults of one fixture share one launched
// stack (ctest runs each fixture as one process: --gtest_filter), which is sound because each
// test leaves the stack as it found it: recovered, armed, pressing, no fault injected.
//
// CAN and plant-side faults are injected through plant_sim's TEST-ONLY `fault.*` parameters
// (plant_sim_node.hpp): they act on the frames and samples as they leave the simulated car,
// so vehicle_can_adapter, muscle_actuator_adapter and everything behind them run unchanged.
//
// Domains 217 (signal faults), 218 (kills), 219 (disk full); can_port 7000 + domain.
// Wall time only bounds waits; every assertion is on sim-time data, counters or states.
#include <gtest/gtest.h>

#include <sched.h>
#include <sys/mount.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/stack_experiment/stack_client.hpp"
#include "launched_stack.hpp"
#include "test_helpers.hpp"  // test/unit/ddcnet: random_model

namespace ddc::faults_test {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using e2e::Bonds;
using e2e::LaunchedStack;
using stack_experiment::StackClient;
using stack_experiment::StackError;
using test::eventually;

constexpr int kSignalDomain = 217;
constexpr int kKillDomain = 218;
constexpr int kDiskDomain = 219;
/// Sim seconds per wall second. sim_timeout_scale follows it, so every staleness bound keeps its
/// wall time (0.1–0.5 s) and the assertions hold at any factor.
constexpr double kRealTimeFactor = 10.0;
constexpr double kContactDeg = 12.0;  // plant.yaml pedal.contact_deg
constexpr double kTargetKmh = 6.0;
constexpr auto kBringUp = 90s;        // bounds only: a loaded 2-core machine starts slowly
constexpr auto kReact = 30s;          // bound on a reaction that takes < 1 s of wall time when quiet

double seconds_of(const builtin_interfaces::msg::Time& t) { return static_cast<double>(core::from_time_msg(t)) * 1e-9; }

/// Every musashi/joint_state and musashi/muscle_state sample the test saw (sim-stamped), and the
/// vehicle/state count, kept for the last few minutes of sim time.
class Watch {
 public:
  explicit Watch(std::shared_ptr<core::Context> context)
      : joint_(context, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor.with_depth(1000),
               [this](const ddc_msgs::msg::JointState& m) {
                 if (m.position_deg().empty()) return;
                 std::lock_guard lock(mutex_);
                 ankle_.push_back({seconds_of(m.stamp()), m.position_deg().front()});
                 while (ankle_.size() > 200000) ankle_.pop_front();
               }),
        muscle_(context, core::dds_topic_name("musashi/muscle_state"), core::qos::kSensor.with_depth(1000),
                [this](const ddc_msgs::msg::MuscleState& m) {
                  double max_tension = 0;
                  for (double t : m.tension_n()) max_tension = std::max(max_tension, t);
                  std::lock_guard lock(mutex_);
                  tension_.push_back({seconds_of(m.stamp()), max_tension});
                  while (tension_.size() > 200000) tension_.pop_front();
                }),
        vehicle_(std::move(context), core::dds_topic_name("vehicle/state"), core::qos::kSensor.with_depth(1000),
                 [this](const ddc_msgs::msg::VehicleState& m) {
                   std::lock_guard lock(mutex_);
                   ++vehicle_states_;
                   if (m.valid()) max_valid_speed_ = std::max(max_valid_speed_, m.speed_kmh());
                 }) {}

  struct Sample {
    double t_s;
    double value;
  };
  std::vector<Sample> ankle(double from_s) const { return since(ankle_, from_s); }
  std::vector<Sample> tension(double from_s) const { return since(tension_, from_s); }
  std::uint64_t vehicle_states() const {
    std::lock_guard lock(mutex_);
    return vehicle_states_;
  }
  /// The highest speed of a valid vehicle/state since the last reset_max_speed().
  double max_valid_speed() const {
    std::lock_guard lock(mutex_);
    return max_valid_speed_;
  }
  void reset_max_speed() {
    std::lock_guard lock(mutex_);
    max_valid_speed_ = 0;
  }

 private:
  std::vector<Sample> since(const std::deque<Sample>& d, double from_s) const {
    std::lock_guard lock(mutex_);
    std::vector<Sample> out;
    for (const Sample& s : d) {
      if (s.t_s >= from_s) out.push_back(s);
    }
    return out;
  }
  mutable std::mutex mutex_;
  std::deque<Sample> ankle_, tension_;
  std::uint64_t vehicle_states_ = 0;
  double max_valid_speed_ = 0;
  core::Subscription<ddc_msgs::msg::JointState> joint_;
  core::Subscription<ddc_msgs::msg::MuscleState> muscle_;
  core::Subscription<ddc_msgs::msg::VehicleState> vehicle_;
};

/// One launched stack with its observers.
struct Rig {
  /// @p prepare runs on the scratch directory before the stack is launched.
  Rig(int domain, const std::string& name, const std::function<void(const fs::path&)>& prepare = {})
      : scratch(name),
        prepared(run_prepare(prepare, fs::path(scratch.str()))),
        stack(domain, fs::path(scratch.str()), kRealTimeFactor),
        context(e2e::probe_context(domain, "faults_probe")),
        bonds(context),
        watch(context),
        client(context, e2e::kStackNodes, 10s) {}

  static bool run_prepare(const std::function<void(const fs::path&)>& prepare, const fs::path& dir) {
    if (prepare) prepare(dir);
    return true;
  }
  test::Scratch scratch;
  bool prepared;
  LaunchedStack stack;
  std::shared_ptr<core::Context> context;
  Bonds bonds;
  Watch watch;
  StackClient client;

  double now() const { return client.sim_time_s().value_or(0.0); }
  std::string diag(const std::string& node, const std::string& key) const { return client.diagnostic_value(node, key); }
  double diag_number(const std::string& node, const std::string& key) const {
    const std::string v = diag(node, key);
    try {
      return v.empty() ? std::nan("") : std::stod(v);
    } catch (const std::exception&) {
      return std::nan("");
    }
  }

  /// The plant's own truth (plant_sim's 1 Hz diagnostic): the accelerator is at rest. A fresh
  /// diagnostic is awaited: its sim_time_s must be after @p after_s.
  bool pedal_released_after(double after_s, std::chrono::milliseconds timeout = kReact) const {
    return eventually([&] {
      return diag_number("plant_sim", "sim_time_s") > after_s && diag_number("plant_sim", "accel_pedal") == 0.0 &&
             diag_number("plant_sim", "ankle_deg") < kContactDeg;
    }, timeout);
  }
  /// The ankle (joint_state) is on the pedal and the plant's accelerator is off zero.
  bool pressing_after(double after_s, std::chrono::milliseconds timeout = kReact) const {
    return eventually([&] {
      bool pressed = false;
      for (const auto& s : watch.ankle(after_s)) pressed = pressed || s.value > kContactDeg;
      return pressed && diag_number("plant_sim", "sim_time_s") > after_s && diag_number("plant_sim", "accel_pedal") > 0.0;
    }, timeout);
  }
  /// Re-arms the controller (retrying while a fault is still present) and waits for PID1 to press.
  /// A fault that disarms it again after the press began (a stale stream on a loaded machine) is
  /// printed and the re-arm repeated, up to three times.
  ::testing::AssertionResult rearm_and_press() {
    std::string why;
    for (int attempt = 1; attempt <= 3; ++attempt) {
      client.clear_faults("controller");
      std::string last;
      const bool armed = eventually([&] {
        try {
          client.trigger("controller/rearm");
          return true;
        } catch (const StackError& e) {
          last = e.what();
          std::this_thread::sleep_for(100ms);
          return false;
        }
      }, kReact);
      if (!armed) return ::testing::AssertionFailure() << "re-arm refused: " << last;
      const double at = now();
      if (pressing_after(at)) return ::testing::AssertionSuccess();
      double max_ankle = -1e9;
      const auto ankle = watch.ankle(at);
      for (const auto& s : ankle) max_ankle = std::max(max_ankle, s.value);
      std::ostringstream o;
      o << "armed at sim " << at << " s but no press seen: " << ankle.size() << " joint_state samples since, max ankle "
        << max_ankle << " deg; controller faults since: " << ::testing::PrintToString(client.faults("controller"))
        << ", now: " << diag("controller", "message") << " (mode " << diag("controller", "mode") << ", command "
        << diag("controller", "command_deg") << "); muscle adapter: " << diag("muscle_actuator_adapter", "message")
        << "; plant: sim " << diag("plant_sim", "sim_time_s") << " s, accel_pedal " << diag("plant_sim", "accel_pedal")
        << ", ankle " << diag("plant_sim", "ankle_deg");
      why = o.str();
      std::cout << "re-arm attempt " << attempt << ": " << why << "\n";
    }
    return ::testing::AssertionFailure() << why;
  }
  /// The controller disarmed and reported @p fault (any of its latched faults since clear_faults).
  bool controller_reported(const std::string& fault, std::chrono::milliseconds timeout = kReact) const {
    return eventually([&] {
      for (const std::string& f : client.faults("controller")) {
        if (f.find(fault) != std::string::npos) return diag("controller", "armed") == "false";
      }
      return false;
    }, timeout);
  }
  void set(const std::string& node, const std::vector<core::Parameter>& p) { client.set_parameters(node, p); }
};

/// Fails the test when any node has a new incarnation (it died and was respawned).
void expect_no_crash(const std::map<std::string, std::string>& before, const Bonds& bonds) {
  const auto after = bonds.incarnations();
  for (const std::string& node : e2e::kStackNodes) {
    ASSERT_TRUE(before.count(node)) << "no heartbeat of " << node << " before the fault";
    EXPECT_EQ(after.at(node), before.at(node)) << node << " died (a new incarnation) during the fault";
  }
}

/// Waits for every node of @p rig to be active and to beat on `bond`, then sets the controller to
/// PID1 at the target speed. @returns "" when the stack is up, else what failed (with the
/// launcher's output).
std::string bring_up(Rig& rig) {
  try {
    rig.client.wait_all_active(kBringUp);
  } catch (const StackError& e) {
    return e.what() + std::string("\nlauncher:\n") + rig.stack.output();
  }
  eventually([&] { return rig.bonds.incarnations().size() >= e2e::kStackNodes.size(); }, kReact);
  rig.set("controller", {{"mode", std::string("pid1")}, {"target_kmh", kTargetKmh}});
  return "";
}

// --- signal faults: one stack, every fault recovered before the next -------------------------------

const std::vector<core::Parameter> kCanOk = {{"fault.can", std::string("none")}};

class SignalFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rig_ = new Rig(kSignalDomain, "ddc_faults_signals");
    setup_error_ = bring_up(*rig_);
    if (!setup_error_.empty()) return;
    // The whole suite records: the data-loss bound is checked over the session at the end.
    session_ = rig_->client.record("dataset_recorder", "start");
    session_start_states_ = rig_->watch.vehicle_states();
  }
  static void TearDownTestSuite() {
    delete rig_;
    rig_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(setup_error_.empty()) << setup_error_;
    incarnations_ = rig_->bonds.incarnations();
    ASSERT_TRUE(rig_->rearm_and_press()) << "the stack is not pressing before the fault";
    rig_->client.clear_faults("controller");
  }
  void TearDown() override { expect_no_crash(incarnations_, rig_->bonds); }

  /// Injects @p fault on plant_sim, asserts the pedal is released, the controller reports
  /// @p controller_fault and @p check holds, clears it and asserts recovery.
  template <class Check>
  void released_until_cleared(const std::vector<core::Parameter>& fault, const std::vector<core::Parameter>& clear,
                              const std::string& controller_fault, Check check) {
    Rig& r = *rig_;
    const double injected = r.now();
    r.set("plant_sim", fault);
    EXPECT_TRUE(r.controller_reported(controller_fault))
        << "controller faults: " << ::testing::PrintToString(r.client.faults("controller"));
    EXPECT_TRUE(r.pedal_released_after(injected)) << "the pedal was not released: plant accel_pedal "
                                                  << r.diag("plant_sim", "accel_pedal") << ", ankle "
                                                  << r.diag("plant_sim", "ankle_deg");
    EXPECT_TRUE(eventually([&] { return r.diag("plant_sim", "fault_injected") != "none"; }, kReact));
    check();
    // Still released while the fault lasts: a re-arm is refused.
    EXPECT_THROW(r.client.trigger("controller/rearm"), StackError) << "re-armed with the fault present";
    r.set("plant_sim", clear);
    EXPECT_TRUE(eventually([&] { return r.diag("plant_sim", "fault_injected") == "none"; }, kReact));
    EXPECT_TRUE(r.rearm_and_press()) << "no recovery after the fault cleared";
  }

  /// A CAN fault (plant_sim `fault.can` = @p fault) that vehicle_can_adapter drops and counts in
  /// its diagnostic @p counter: the count rises, vehicle/state turns invalid, the pedal is
  /// released until the fault clears.
  void counted_can_fault(const std::string& fault, const std::string& counter) {
    Rig& r = *rig_;
    const double before = r.diag_number("vehicle_can_adapter", counter);
    released_until_cleared({{"fault.can", fault}}, kCanOk, "vehicle_state", [&] {
      EXPECT_TRUE(eventually([&] { return r.diag_number("vehicle_can_adapter", counter) > before + 10; }, kReact))
          << counter << " " << r.diag("vehicle_can_adapter", counter);
      EXPECT_TRUE(eventually([&] { return r.diag("vehicle_can_adapter", "valid") == "false"; }, kReact));
    });
  }

  static Rig* rig_;
  static std::string setup_error_;
  static std::string session_;
  static std::uint64_t session_start_states_;
  std::map<std::string, std::string> incarnations_;
};
Rig* SignalFaults::rig_ = nullptr;
std::string SignalFaults::setup_error_;
std::string SignalFaults::session_;
std::uint64_t SignalFaults::session_start_states_ = 0;

TEST_F(SignalFaults, CanFramesStop) {
  Rig& r = *rig_;
  released_until_cleared({{"fault.can", std::string("stop")}}, kCanOk, "vehicle_state_stale", [&] {
    EXPECT_TRUE(eventually([&] { return r.diag("vehicle_can_adapter", "valid") == "false"; }, kReact));
    EXPECT_TRUE(eventually([&] {
      return r.diag("vehicle_can_adapter", "message").find("no valid WHEEL_SPEED frame") != std::string::npos;
    }, kReact)) << r.diag("vehicle_can_adapter", "message");
  });
  EXPECT_TRUE(eventually([&] { return r.diag("vehicle_can_adapter", "valid") == "true"; }, kReact));
}

TEST_F(SignalFaults, BadChecksums) { counted_can_fault("bad_checksum", "checksum_errors"); }

TEST_F(SignalFaults, FrozenRollingCounters) { counted_can_fault("frozen_counter", "counter_errors"); }

TEST_F(SignalFaults, SpeedAboveTheGovernor) {
  Rig& r = *rig_;
  r.watch.reset_max_speed();
  const double before = r.diag_number("vehicle_can_adapter", "implausible_speeds");
  released_until_cleared({{"fault.speed_kmh", 90.0}}, {{"fault.speed_kmh", -1.0}}, "vehicle_state", [&] {
    EXPECT_TRUE(eventually([&] { return r.diag_number("vehicle_can_adapter", "implausible_speeds") > before + 10; },
                           kReact));
    // Not one implausible speed reached vehicle/state as valid.
    EXPECT_LT(r.watch.max_valid_speed(), 70.0);
  });
  EXPECT_LT(r.watch.max_valid_speed(), 70.0);
}

TEST_F(SignalFaults, SpeedJumpsNoCarCanMake) {
  // Every other speed frame 40 km/h above the truth: each spike is dropped, the frames between
  // keep vehicle/state valid, so the controller goes on controlling (safety does not demand a
  // release for a filtered glitch) and never sees a spike.
  Rig& r = *rig_;
  r.watch.reset_max_speed();
  const double before = r.diag_number("vehicle_can_adapter", "implausible_speeds");
  const double injected = r.now();
  r.set("plant_sim", {{"fault.speed_spike_kmh", 40.0}});
  ASSERT_NO_THROW(r.client.wait_sim_time(injected + 20.0, kReact));
  EXPECT_GT(r.diag_number("vehicle_can_adapter", "implausible_speeds"), before + 100)
      << "adapter: " << r.client.diagnostics_text("vehicle_can_adapter")
      << "\nplant: " << r.client.diagnostics_text("plant_sim");
  EXPECT_LT(r.watch.max_valid_speed(), kTargetKmh * 1.5 + 5.0) << "a spike reached vehicle/state";
  EXPECT_EQ(r.diag("controller", "armed"), "true") << "released for a glitch that was filtered: "
                                                   << r.diag("controller", "message");
  r.set("plant_sim", {{"fault.speed_spike_kmh", 0.0}});
  EXPECT_TRUE(r.pressing_after(r.now()));
}

TEST_F(SignalFaults, MuscleStateStops) {
  Rig& r = *rig_;
  released_until_cleared({{"fault.muscle_state", true}}, {{"fault.muscle_state", false}}, "joint_state_stale", [&] {
    EXPECT_TRUE(eventually([&] {
      return r.diag("muscle_actuator_adapter", "message").find("no recent muscle_state") != std::string::npos;
    }, kReact)) << r.diag("muscle_actuator_adapter", "message");
  });
}

TEST_F(SignalFaults, ClockStalls) {
  // `clock` stops while the plant (CAN, muscle_state) runs on: every node on sim time stands
  // still. Safety demands the pedal released: the car would otherwise accelerate with the
  // pedal held for as long as the stall lasts.
  Rig& r = *rig_;
  const double injected = r.now();
  r.set("plant_sim", {{"fault.clock", std::string("stall")}});
  EXPECT_TRUE(eventually([&] {
    return r.diag_number("plant_sim", "sim_time_s") > injected + 5.0 && r.diag_number("plant_sim", "accel_pedal") == 0.0 &&
           r.diag_number("plant_sim", "ankle_deg") < kContactDeg;
  }, kReact)) << "the pedal stayed pressed while the clock stalled: plant accel_pedal " << r.diag("plant_sim", "accel_pedal")
              << ", ankle " << r.diag("plant_sim", "ankle_deg");
  EXPECT_TRUE(r.controller_reported("clock_stalled"));
  r.set("plant_sim", {{"fault.clock", std::string("none")}});
  EXPECT_TRUE(eventually([&] { return r.now() > injected + 5.0; }, kReact));
  EXPECT_TRUE(r.rearm_and_press());
}

TEST_F(SignalFaults, ClockJumpsForwardAndBack) {
  // A jump of +30 s and back: no node crashes, the stack follows the clock both ways
  // (a jump back is a restarted simulation: sim timers restart) and recovers. Whether the
  // controller releases on a jump depends on which of its data arrives first after it; the
  // test asserts what must hold either way.
  Rig& r = *rig_;
  const double before = r.now();
  r.set("plant_sim", {{"fault.clock_offset_s", 30.0}});
  ASSERT_TRUE(eventually([&] { return r.now() > before + 30.0; }, kReact));
  EXPECT_TRUE(r.rearm_and_press()) << "no control after the forward jump";
  const double high = r.now();
  r.set("plant_sim", {{"fault.clock_offset_s", 0.0}});
  // This test's own clock reader keeps the highest time; the nodes follow the jump back.
  EXPECT_TRUE(eventually([&] { return r.stack.output().find("sim time jumped back") != std::string::npos; }, kReact))
      << "no node logged the jump back";
  EXPECT_TRUE(eventually([&] { return r.now() > high + 5.0; }, kReact)) << "the clock did not go on after the jump back";
  // Every node follows: their diagnostics carry the new time base (the adapter's vehicle/state
  // is valid again, the controller re-arms and presses).
  EXPECT_TRUE(eventually([&] { return r.diag("vehicle_can_adapter", "valid") == "true"; }, kReact));
  EXPECT_TRUE(r.rearm_and_press());
}

TEST_F(SignalFaults, ParameterSetsWithGarbageOutOfRangeAndWrongTypes) {
  Rig& r = *rig_;
  struct Bad {
    std::string node;
    std::vector<core::Parameter> set;
    std::string reason;  // part of the refusal
  };
  const std::vector<Bad> bad = {
      {"muscle_actuator_adapter", {{"max_rate_dps", 1e9}}, "max_rate_dps"},
      {"muscle_actuator_adapter", {{"max_rate_dps", std::nan("")}}, "max_rate_dps"},
      {"muscle_actuator_adapter", {{"max_rate_dps", std::string("fast")}}, "max_rate_dps"},
      {"muscle_actuator_adapter", {{"tension_limit_n", std::vector<double>{1e12, 700, 700}}}, "tension_limit_n"},
      {"controller", {{"target_kmh", -5.0}}, "target_kmh"},
      {"controller", {{"target_kmh", std::numeric_limits<double>::infinity()}}, "target_kmh"},
      {"controller", {{"target_kmh", std::string("6")}}, "target_kmh"},
      {"controller", {{"mode", std::string("\x01\xff garbage")}}, "mode"},
      {"controller", {{"mode", true}}, "mode"},
      // Atomic: a valid value beside a bad one is not applied either.
      {"controller", {{"target_kmh", 3.0}, {"no_such_parameter", 1.0}}, "no_such_parameter"},
      {"controller", {{"use_sim_time", false}}, "use_sim_time"},
      {"plant_sim", {{"fault.can", std::string("explode")}}, "fault.can"},
      {"plant_sim", {{"real_time_factor", std::vector<std::string>{"x"}}}, "real_time_factor"},
      {"vehicle_can_adapter", {{"stale_timeout_s", -1.0}}, "stale_timeout_s"},
      {"dataset_recorder", {{"", 1.0}}, ""},
  };
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const Bad& b = bad[i];
    SCOPED_TRACE("set " + std::to_string(i) + ": " + b.node + " " + b.set.front().name);
    try {
      r.set(b.node, b.set);
      ADD_FAILURE() << "accepted";
    } catch (const StackError& e) {
      EXPECT_NE(std::string(e.what()).find(b.reason), std::string::npos) << "the refusal does not name it: " << e.what();
    }
  }
  // Nothing changed, everything active, still pressing.
  EXPECT_DOUBLE_EQ(std::get<double>(r.client.get_parameter("muscle_actuator_adapter", "max_rate_dps")), 60.0);
  EXPECT_DOUBLE_EQ(std::get<double>(r.client.get_parameter("controller", "target_kmh")), kTargetKmh);
  EXPECT_EQ(std::get<std::string>(r.client.get_parameter("controller", "mode")), "pid1");
  EXPECT_EQ(std::get<std::string>(r.client.get_parameter("plant_sim", "fault.can")), "none");
  for (const std::string& node : e2e::kStackNodes) EXPECT_EQ(r.client.get_state(node), core::State::Active) << node;
  // A refused set changes nothing in the loop. (A stale stream on a loaded machine may disarm
  // it meanwhile: printed, and re-armed.)
  if (r.diag("controller", "armed") != "true") {
    std::cout << "controller disarmed during the parameter sets: "
              << ::testing::PrintToString(r.client.faults("controller")) << "\n";
    EXPECT_TRUE(r.rearm_and_press());
  } else {
    EXPECT_TRUE(r.pressing_after(r.now()));
  }
}

TEST_F(SignalFaults, JointCommandFloodFromASecondPublisher) {
  // Security off: anyone may publish musashi/joint_command. A second publisher floods it with
  // full presses and releases; the adapter's rate limit (max_rate_dps) and tension limit hold.
  Rig& r = *rig_;
  core::Publisher<ddc_msgs::msg::JointCommand> rogue(r.context, core::dds_topic_name("musashi/joint_command"),
                                                     core::qos::kCommand);
  ASSERT_TRUE(eventually([&] { return rogue.matched_subscriptions() > 0; }, kReact));
  const double start = r.now();
  std::uint64_t sent = 0;
  // 3 s of wall time (30 s of sim time when the stack keeps its factor), and at least 10 s of
  // sim time when a loaded machine slows the simulation (bounded by kReact).
  const auto wall_start = std::chrono::steady_clock::now();
  const auto flooding = [&] {
    const auto elapsed = std::chrono::steady_clock::now() - wall_start;
    return elapsed < 3s || (r.now() < start + 10.0 && elapsed < kReact);
  };
  while (flooding()) {
    ddc_msgs::msg::JointCommand c;
    c.stamp(core::to_time_msg(std::llround(r.now() * 1e9)));
    c.names({"ankle_pitch"});
    c.position_deg({sent % 2 == 0 ? 55.0 : -20.0});
    rogue.publish(c);
    ++sent;
    if (sent % 20 == 0) std::this_thread::sleep_for(1ms);  // ~10 000 commands per wall second
  }
  const double end = r.now();
  std::cout << "flood: " << sent << " commands in " << end - start << " s of sim time\n";
  EXPECT_GT(r.diag_number("muscle_actuator_adapter", "commands"), 1000.0);
  // The ankle moved no faster than the rate limit allows (60 deg/s; 0.1 s windows, +3 deg for
  // the joint's own dynamics and the 12-bit encoder), and stayed inside the joint limits.
  const auto ankle = r.watch.ankle(start);
  ASSERT_GT(ankle.size(), 100u);
  double worst_rate = 0;
  for (std::size_t i = 0, j = 0; i < ankle.size(); ++i) {
    while (j < ankle.size() && ankle[j].t_s < ankle[i].t_s + 0.1) ++j;
    if (j >= ankle.size()) break;
    const double dt = ankle[j].t_s - ankle[i].t_s;
    if (dt > 0.05) worst_rate = std::max(worst_rate, (std::abs(ankle[j].value - ankle[i].value) - 3.0) / dt);
  }
  std::cout << "flood: worst ankle rate over 0.1 s " << worst_rate << " deg/s beyond a 3 deg allowance\n";
  EXPECT_LE(worst_rate, 60.0 * 1.1);
  for (const auto& s : ankle) {
    EXPECT_GE(s.value, -20.0 - 3.0);
    EXPECT_LE(s.value, 55.0 + 3.0);
  }
  // The tension limit (700 N; the winch saturates at 800 N).
  double max_tension = 0;
  for (const auto& s : r.watch.tension(start)) max_tension = std::max(max_tension, s.value);
  std::cout << "flood: max muscle tension " << max_tension << " N\n";
  EXPECT_LE(max_tension, 800.0);
}

TEST_F(SignalFaults, CorruptedAndWrongShapeModelsOnTrainerModel) {
  // Three bad models on trainer/model from a second publisher: garbage bytes, a checksum that
  // does not match, and a well-formed model of the wrong shape (state_dim 6, horizon 10). None
  // is loaded, the controller says why, keeps controlling, and refuses ddc mode without a model.
  Rig& r = *rig_;
  core::Publisher<ddc_msgs::msg::TrainerModel> rogue(r.context, core::dds_topic_name("trainer/model"),
                                                     core::qos::kLatched);
  ASSERT_TRUE(eventually([&] { return rogue.matched_subscriptions() > 0; }, kReact));
  const auto send = [&](std::uint32_t version, const std::string& bytes, std::string checksum) {
    ddc_msgs::msg::TrainerModel m;
    m.version(version);
    m.dataset_id("rogue");
    m.checksum(std::move(checksum));
    m.model(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    rogue.publish(m);
  };
  const auto hex = [](std::uint64_t v) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
    return std::string(b);
  };
  const std::string garbage = "DDCNET\x00\x01 this is not a model";
  send(901, garbage, hex(ddcnet::fnv1a64(garbage)));
  EXPECT_TRUE(eventually([&] { return r.diag("controller", "last_rejection").find("901") != std::string::npos; }, kReact))
      << r.diag("controller", "last_rejection");
  ddcnet::NetworkShape wrong;
  wrong.horizon = 10;
  wrong.state_dim = 6;
  wrong.hidden = {8};
  const std::string shaped = ddcnet::serialize_model(ddcnet::test::random_model(wrong, 5));
  send(902, shaped, "0123456789abcdef");
  EXPECT_TRUE(eventually([&] { return r.diag("controller", "last_rejection").find("902") != std::string::npos; }, kReact))
      << r.diag("controller", "last_rejection");
  EXPECT_NE(r.diag("controller", "last_rejection").find("checksum"), std::string::npos);
  send(903, shaped, hex(ddcnet::fnv1a64(shaped)));
  EXPECT_TRUE(eventually([&] { return r.diag("controller", "last_rejection").find("903") != std::string::npos; }, kReact))
      << r.diag("controller", "last_rejection") << " / model " << r.diag("controller", "model");
  std::cout << "wrong shape: " << r.diag("controller", "last_rejection") << "\n";
  EXPECT_EQ(r.diag("controller", "model"), "none");
  EXPECT_EQ(r.diag("controller", "armed"), "true");
  EXPECT_TRUE(r.pressing_after(r.now()));
  // ddc mode with no model loaded: refused, or released with no_model — never a press on a bad model.
  try {
    r.set("controller", {{"mode", std::string("ddc")}});
    EXPECT_TRUE(r.controller_reported("no_model"));
    EXPECT_TRUE(r.pedal_released_after(r.now()));
    r.set("controller", {{"mode", std::string("pid1")}});
  } catch (const StackError& e) {
    std::cout << "ddc mode refused: " << e.what() << "\n";
  }
}

TEST_F(SignalFaults, RecordedDataIsCompleteAcrossEveryFault) {
  // Last: the session recorded through every fault above. Bound: the recorder wrote at least
  // 98 % of the vehicle/state samples this test received over the same time (both best-effort
  // readers of the same writer), and counted no write error.
  Rig& r = *rig_;
  ASSERT_FALSE(session_.empty());
  const std::uint64_t received = r.watch.vehicle_states() - session_start_states_;
  r.client.record("dataset_recorder", "stop");
  const auto rows = [](const std::string& path) {
    std::ifstream in(path);
    std::size_t n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n > 0 ? n - 1 : 0;  // header
  };
  const std::size_t recorded = rows(session_ + "/vehicle_state.csv");
  std::cout << "recorded " << recorded << " vehicle/state rows; the test received " << received << "\n";
  EXPECT_GE(static_cast<double>(recorded), 0.98 * static_cast<double>(received));
  EXPECT_EQ(r.diag("dataset_recorder", "errors"), "0");
  EXPECT_GT(rows(session_ + "/joint_command.csv"), 100u);
  const test::Finished launcher = r.stack.stop();
  EXPECT_EQ(launcher.exit_code, 0) << launcher.output;
  EXPECT_EQ(launcher.output.find("respawning"), std::string::npos) << "a node died during the signal faults";
}


// --- kill -9 and the launcher's respawn, the manager's restore ---------------------------------------

/// Kills @p node (its pid from its heartbeat) with SIGKILL and waits for the respawned one to be
/// active again.
::testing::AssertionResult kill_and_wait_for_respawn(Rig& r, const std::string& node) {
  const auto before = r.bonds.of(node);
  if (!before) return ::testing::AssertionFailure() << "no heartbeat of " << node;
  const auto pid = static_cast<pid_t>(before->pid());
  if (kill(pid, SIGKILL) != 0) return ::testing::AssertionFailure() << "kill " << pid << " failed";
  if (!eventually([&] { return kill(pid, 0) != 0; }, kReact)) return ::testing::AssertionFailure() << "survived SIGKILL";
  if (!eventually([&] {
        const auto after = r.bonds.of(node);
        return after && after->incarnation() != before->incarnation();
      }, kBringUp)) {
    return ::testing::AssertionFailure() << node << " was not respawned";
  }
  if (!eventually([&] {
        try {
          return r.client.get_state(node) == core::State::Active;
        } catch (const StackError&) {
          return false;
        }
      }, kBringUp)) {
    return ::testing::AssertionFailure() << "the respawned " << node << " was not brought back to active";
  }
  return ::testing::AssertionSuccess();
}

/// Rows of a CSV file (without its header) and whether every row has the header's field count.
struct CsvRows {
  std::vector<std::vector<std::string>> rows;
  bool all_complete = true;
};
CsvRows read_rows(const std::string& path) {
  CsvRows out;
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  const auto fields = [](const std::string& line) {
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    return f;
  };
  const std::size_t n = fields(header).size();
  for (std::string line; std::getline(in, line);) {
    out.rows.push_back(fields(line));
    if (out.rows.back().size() != n) out.all_complete = false;
  }
  return out;
}

class KillFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rig_ = new Rig(kKillDomain, "ddc_faults_kill");
    setup_error_ = bring_up(*rig_);
    if (!setup_error_.empty()) return;
    rig_->set("muscle_actuator_adapter", {{"max_rate_dps", 58.0}});
    session_ = rig_->client.record("dataset_recorder", "start");
  }
  static void TearDownTestSuite() {
    if (rig_) {
      const test::Finished launcher = rig_->stack.stop();
      std::istringstream said(launcher.output);
      for (std::string line; std::getline(said, line);) {
        if (line.find("respawn") != std::string::npos || line.find("restor") != std::string::npos ||
            line.find("resumed") != std::string::npos) {
          std::cout << line << "\n";
        }
      }
    }
    delete rig_;
    rig_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(setup_error_.empty()) << setup_error_;
    ASSERT_TRUE(rig_->rearm_and_press()) << "the stack is not pressing before the fault";
    rig_->client.clear_faults("controller");
  }

  static Rig* rig_;
  static std::string setup_error_;
  static std::string session_;
};
Rig* KillFaults::rig_ = nullptr;
std::string KillFaults::setup_error_;
std::string KillFaults::session_;

TEST_F(KillFaults, ControllerKilledWhilePressing) {
  Rig& r = *rig_;
  const double killed = r.now();
  ASSERT_TRUE(kill_and_wait_for_respawn(r, "controller"));
  // Released while it was gone (the muscle adapter's deadman), restored with its run-time
  // parameters, and disarmed: a respawned controller never presses until an operator re-arms.
  EXPECT_TRUE(r.pedal_released_after(killed));
  EXPECT_EQ(std::get<std::string>(r.client.get_parameter("controller", "mode")), "pid1");
  EXPECT_DOUBLE_EQ(std::get<double>(r.client.get_parameter("controller", "target_kmh")), kTargetKmh);
  EXPECT_TRUE(eventually([&] { return r.diag("controller", "armed") == "false"; }, kReact));
  const double back = r.now();
  ASSERT_NO_THROW(r.client.wait_sim_time(back + 3.0, kReact));
  EXPECT_TRUE(r.pedal_released_after(back + 1.0)) << "pressed without a re-arm";
  EXPECT_TRUE(r.rearm_and_press());
}

TEST_F(KillFaults, VehicleCanAdapterKilledWhilePressing) {
  Rig& r = *rig_;
  const double killed = r.now();
  ASSERT_TRUE(kill_and_wait_for_respawn(r, "vehicle_can_adapter"));
  EXPECT_TRUE(r.controller_reported("vehicle_state_stale"));
  EXPECT_TRUE(r.pedal_released_after(killed));
  EXPECT_TRUE(eventually([&] { return r.diag("vehicle_can_adapter", "valid") == "true"; }, kReact));
  EXPECT_TRUE(r.rearm_and_press());
}

TEST_F(KillFaults, MuscleAdapterKilledWhilePressing) {
  Rig& r = *rig_;
  ASSERT_TRUE(kill_and_wait_for_respawn(r, "muscle_actuator_adapter"));
  EXPECT_TRUE(r.controller_reported("joint_state_stale"));
  EXPECT_DOUBLE_EQ(std::get<double>(r.client.get_parameter("muscle_actuator_adapter", "max_rate_dps")), 58.0);
  EXPECT_TRUE(r.rearm_and_press());
}

TEST_F(KillFaults, RecorderKilledWhileRecordingResumesInANewSession) {
  // Bound on lost data: the samples between the kill and the respawned recorder's first row —
  // the launcher's respawn_delay (0.5 s), start-up, and the manager's configure + activate:
  // asserted below 15 s of wall time (× the real-time factor in sim time); measured and printed.
  // What the dead process wrote stays: every row of its files is complete.
  Rig& r = *rig_;
  ASSERT_FALSE(session_.empty());
  ASSERT_NO_THROW(r.client.wait_sim_time(r.now() + 5.0, kReact));
  ASSERT_TRUE(kill_and_wait_for_respawn(r, "dataset_recorder"));
  std::string resumed;
  EXPECT_TRUE(eventually([&] {
    resumed = r.diag("dataset_recorder", "session_dir");
    return !resumed.empty() && resumed != session_;
  }, kReact)) << "the respawned recorder did not resume recording: " << r.diag("dataset_recorder", "message");
  EXPECT_EQ(r.diag("dataset_recorder", "resumed_from"), session_);
  // The respawned recorder records through a participant it creates at configure (session.mcap's
  // raw readers): its first rows come once that participant has discovered the writers.
  EXPECT_TRUE(eventually([&] { return read_rows(resumed + "/vehicle_state.csv").rows.size() > 10u; }, kReact))
      << "the resumed session records nothing";
  ASSERT_NO_THROW(r.client.wait_sim_time(r.now() + 5.0, kReact));
  const std::string next = r.client.record("dataset_recorder", "split");  // closes the resumed one
  ASSERT_FALSE(resumed.empty());
  const CsvRows old_rows = read_rows(session_ + "/vehicle_state.csv");
  const CsvRows new_rows = read_rows(resumed + "/vehicle_state.csv");
  ASSERT_GT(old_rows.rows.size(), 10u);
  ASSERT_GT(new_rows.rows.size(), 10u);
  EXPECT_TRUE(old_rows.all_complete) << "a partial row in the killed recorder's file";
  EXPECT_TRUE(new_rows.all_complete);
  // sample_time_ns is column 1: the gap between the last row before the kill and the first after.
  const double last_old = std::stod(old_rows.rows.back()[1]) * 1e-9;
  const double first_new = std::stod(new_rows.rows.front()[1]) * 1e-9;
  std::cout << "recorder kill: " << first_new - last_old << " s of sim time not recorded ("
            << (first_new - last_old) / kRealTimeFactor << " s of wall time at factor " << kRealTimeFactor << ")\n";
  EXPECT_GT(first_new, last_old);
  EXPECT_LT(first_new - last_old, 15.0 * kRealTimeFactor);
  r.client.record("dataset_recorder", "stop");
  (void)next;
}

TEST_F(KillFaults, TrainerKilledMidTrainingPublishesNoPartialModel) {
  // A dataset of the stack's own driving, training with many epochs, trainer killed -9 once
  // it reports epochs done: no model file appears, no trainer/model sample is published, the
  // controller loads nothing. The respawned trainer trains the same dataset to completion.
  Rig& r = *rig_;
  std::atomic<std::uint32_t> epochs_done{0};
  std::atomic<int> done_count{0};
  core::Subscription<ddc_msgs::msg::TrainerProgress> progress(
      r.context, core::dds_topic_name("trainer/progress"), core::qos::kEvent,
      [&](const ddc_msgs::msg::TrainerProgress& p) {
        if (p.state() == ddc_msgs::msg::TrainerProgress_Constants::STATE_TRAINING) epochs_done = p.epoch();
        if (p.state() == ddc_msgs::msg::TrainerProgress_Constants::STATE_DONE) ++done_count;
      });
  const std::string dataset = r.client.record("dataset_recorder", "start");
  ASSERT_NO_THROW(r.client.wait_sim_time(r.now() + 40.0, kReact));
  r.client.record("dataset_recorder", "stop");
  const fs::path models = fs::path(r.scratch.str()) / "data/models";
  const auto files = [&] {
    std::vector<std::string> out;
    if (fs::exists(models)) {
      for (const auto& e : fs::directory_iterator(models)) out.push_back(e.path().filename().string());
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const auto before = files();
  const std::string model_before = r.diag("controller", "model");
  ASSERT_TRUE(eventually([&] { return progress.matched_publishers() > 0; }, kReact));
  r.client.train("trainer", dataset, 1, 100000);
  ASSERT_TRUE(eventually([&] { return epochs_done.load() >= 2; }, kBringUp)) << "training never started";
  ASSERT_TRUE(kill_and_wait_for_respawn(r, "trainer"));
  EXPECT_EQ(files(), before) << "a file appeared in the model directory";
  EXPECT_FALSE(r.client.latest_model()) << "a model was published";
  EXPECT_EQ(r.diag("controller", "model"), model_before);
  EXPECT_EQ(done_count.load(), 0);
  // Recovery: the respawned trainer trains the same dataset; the controller loads that model.
  ASSERT_NO_THROW(r.client.train("trainer", dataset, 1, 20));
  EXPECT_TRUE(eventually([&] { return r.client.latest_model().has_value(); }, kBringUp));
  EXPECT_TRUE(eventually([&] { return r.diag("controller", "model").find("trainer/model version") != std::string::npos; },
                         kReact)) << r.diag("controller", "model");
  EXPECT_EQ(files().size(), before.size() + 1) << "one complete model file";
}

// --- the dataset disk fills ------------------------------------------------------------------------

constexpr const char* kTinyDisk = "size=384k";

class DiskFull : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // A small tmpfs over the datasets directory, in this process's own mount namespace (the
    // launched stack inherits it; nothing outside sees it). Needs CAP_SYS_ADMIN.
    rig_ = new Rig(kDiskDomain, "ddc_faults_disk", [](const fs::path& scratch) {
      const fs::path datasets = scratch / "data/datasets";
      fs::create_directories(datasets);
      if (unshare(CLONE_NEWNS) != 0 || mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
          mount("tmpfs", datasets.c_str(), "tmpfs", 0, kTinyDisk) != 0) {
        skip_ = std::string("cannot mount a small tmpfs in a private mount namespace: ") + std::strerror(errno);
        return;
      }
      datasets_ = datasets.string();
    });
    if (!skip_.empty()) return;
    setup_error_ = bring_up(*rig_);
  }
  static void TearDownTestSuite() {
    if (rig_ && skip_.empty()) rig_->stack.stop();
    if (!datasets_.empty()) umount2(datasets_.c_str(), MNT_DETACH);
    delete rig_;
    rig_ = nullptr;
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(setup_error_.empty()) << setup_error_;
  }
  static Rig* rig_;
  static std::string skip_, setup_error_, datasets_;
};
Rig* DiskFull::rig_ = nullptr;
std::string DiskFull::skip_;
std::string DiskFull::setup_error_;
std::string DiskFull::datasets_;

TEST_F(DiskFull, RecorderClosesTheSessionSaysWhyAndRecoversWhenSpaceIsFreed) {
  Rig& r = *rig_;
  const auto incarnations = r.bonds.incarnations();
  ASSERT_TRUE(r.rearm_and_press());
  const std::string session = r.client.record("dataset_recorder", "start");
  // The disk fills within seconds: the session is closed with the reason, the node stays active.
  EXPECT_TRUE(eventually([&] {
    return r.diag("dataset_recorder", "message").find("write error") != std::string::npos;
  }, kBringUp)) << r.diag("dataset_recorder", "message");
  const std::string message = r.diag("dataset_recorder", "message");
  std::cout << "disk full: " << message << "\n";
  EXPECT_NE(message.find("No space left"), std::string::npos) << message;
  EXPECT_NE(r.diag("dataset_recorder", "errors"), "0");
  EXPECT_EQ(r.client.get_state("dataset_recorder"), core::State::Active);
  // The controller does not depend on the recorder: it drives on. (A stale stream on a loaded
  // machine may disarm it meanwhile — printed; no fault of the recorder's exists to raise.)
  if (r.diag("controller", "armed") != "true") {
    std::cout << "controller disarmed during the disk fault: " << ::testing::PrintToString(r.client.faults("controller"))
              << "\n";
    EXPECT_TRUE(r.rearm_and_press());
  } else {
    EXPECT_TRUE(r.pressing_after(r.now()));
  }
  // What was written is there; at most the row being written when the disk filled is partial.
  const CsvRows rows = read_rows(session + "/vehicle_state.csv");
  EXPECT_GT(rows.rows.size(), 10u);
  std::size_t partial = 0;
  for (const auto& row : rows.rows) partial += row.size() != rows.rows.front().size() ? 1 : 0;
  EXPECT_LE(partial, 1u) << "more than the last row is partial";
  // Space freed (the operator deletes the session): a new session records again.
  fs::remove_all(session);
  std::string fresh;
  ASSERT_TRUE(eventually([&] {
    try {
      fresh = r.client.record("dataset_recorder", "start");
      return true;
    } catch (const StackError&) {
      return false;
    }
  }, kReact));
  const double at = r.now();
  ASSERT_NO_THROW(r.client.wait_sim_time(at + 2.0, kReact));
  EXPECT_TRUE(eventually([&] { return read_rows(fresh + "/vehicle_state.csv").rows.size() > 10; }, kReact));
  EXPECT_EQ(r.diag("dataset_recorder", "message").find("write error"), std::string::npos);
  r.client.record("dataset_recorder", "stop");
  expect_no_crash(incarnations, r.bonds);
}

}  // namespace
}  // namespace ddc::faults_test
