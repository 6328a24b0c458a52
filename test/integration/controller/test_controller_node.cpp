// The controller node over loopback DDS in sim time: the test publishes `clock`, plays a trivial
// first-order car (vehicle/state, joint_state from the node's own joint_command), and checks the
// lifecycle, the cold start, the release on stale data and on e-stop, re-arming, mode rules and
// the model hot swap. Every time asserted is node (sim) time, never wall time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/controller_node.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/service.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/train.hpp"

namespace ddc::controller {
namespace {

using namespace std::chrono_literals;
using test::Collector;
using test::eventually;
using DiagnosticArray = diagnostic_msgs::msg::DiagnosticArray;
using JointCommand = ddc_msgs::msg::JointCommand;
using ControllerStatus = ddc_msgs::msg::ControllerStatus;
using Trigger_Request = ddc_srvs::srv::Trigger_Request;
using Trigger_Response = ddc_srvs::srv::Trigger_Response;
namespace Level = diagnostic_msgs::msg::DiagnosticStatus_Constants;

// Domains 170–178, 200–202 and 215–216 are this file's.
constexpr int kLifecycleDomain = 170;
constexpr int kConfigureDomain = 171;
constexpr int kStaleDomain = 172;
constexpr int kColdStartDomain = 173;
constexpr int kEStopDomain = 174;
constexpr int kModelDomain = 175;
constexpr int kShippedFileDomain = 176;
constexpr int kTargetDomain = 177;
constexpr int kDeactivateDomain = 178;
// Mode scheduled (issue 7): domains 200–202.
constexpr int kScheduledDomain = 200;
constexpr int kScheduledSafetyDomain = 201;
constexpr int kScheduledConfigureDomain = 202;
// Ensembles (issue 7 item 5): domains 215–216.
constexpr int kEnsembleDomain = 215;
constexpr int kEnsembleConfigureDomain = 216;
// Issue 12 (the trust gate and the ensemble spread on the stack): domains 220–221.
constexpr int kTrustDomain = 220;
constexpr int kNoTrustDomain = 221;
// Issue 12 item 3 (mode active on the stack): domain 222.
constexpr int kActiveDomain = 222;

constexpr std::int64_t kStepNs = 20'000'000;  // the test's sim step: one safety period
constexpr double kStepS = 0.02;
constexpr double kStaleTimeoutS = 0.3;        // the shipped value
constexpr double kControlPeriodS = 0.2;
constexpr double kUMinDeg = 0.0;
constexpr double kTargetKmh = 3.0;
constexpr double kContactDeg = 12.0;          // the car moves only above it
constexpr int kHorizon = 30;                  // the test model's N: the paper's shape
constexpr auto kCallTimeout = 10s;

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

using ddc::test::param;

/// The shipped parameter file, then sim time and the test's overrides.
std::vector<core::ParameterOverride> params(std::vector<core::ParameterOverride> extra) {
  std::vector<core::ParameterOverride> p = core::load_parameter_file(config("controller.yaml"), "controller");
  p.push_back(param("use_sim_time", true));
  p.insert(p.end(), extra.begin(), extra.end());
  return p;
}

double stamp_s(const builtin_interfaces::msg::Time& t) { return static_cast<double>(core::from_time_msg(t)) * 1e-9; }

bool has_status(const DiagnosticArray& a, std::uint8_t level, const std::string& text) {
  for (const auto& s : a.status()) {
    if (s.name() == "controller" && s.level() == level && s.message().find(text) != std::string::npos) return true;
  }
  return false;
}

/// A synthetic first-order car stream for the test models.
std::vector<ddcnet::StreamRow> tiny_stream() {
  std::vector<ddcnet::StreamRow> rows;
  double v = 0, previous_v = 0, previous_u = kContactDeg;
  for (int k = 0; k < 160; ++k) {
    const double u = kContactDeg + 8.0 + 8.0 * std::sin(0.15 * k) + 4.0 * std::sin(0.41 * k);
    ddcnet::StreamRow r;
    r.time_s = k * kControlPeriodS;
    r.velocity_kmh = v;
    r.acceleration_mps2 = (v - previous_v) / kControlPeriodS / 3.6;
    r.joint_angle_deg = previous_u;
    r.joint_velocity_dps = 0;
    r.command_deg = u;
    r.target_kmh = kTargetKmh;
    rows.push_back(r);
    previous_v = v;
    previous_u = u;
    v += kControlPeriodS * (0.4 * std::max(0.0, u - kContactDeg) - v) / 2.0;
  }
  return rows;
}

/// A tiny DDC-Net trained with ddcnet::train on tiny_stream().
ddcnet::Model train_tiny_model() {
  const std::vector<ddcnet::StreamRow> rows = tiny_stream();
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.hidden = {80, 50, 20};
  ddcnet::TrainOptions options;
  options.epochs = 3;
  options.seed = 11;
  options.dataset_id = "synthetic first-order car";
  return ddcnet::train(rows, shape, options).model;
}

ddc_msgs::msg::TrainerModel model_message(const std::string& bytes, std::uint32_t version, std::uint64_t checksum) {
  ddc_msgs::msg::TrainerModel m;
  m.version(version);
  m.dataset_id("synthetic");
  m.test_loss(0.1);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(checksum));
  m.checksum(hex);
  m.model(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
  return m;
}

/// The controller node, a sim clock, a first-order car and the probes, on one domain.
class Rig {
 public:
  Rig(int domain, std::vector<core::ParameterOverride> overrides)
      : node_context_(test::loopback_context(domain, "controller")),
        probe_(test::loopback_context(domain, "probe")),
        clock_(probe_, core::dds_topic_name("clock"), core::qos::kClock),
        vehicle_(probe_, core::dds_topic_name("vehicle/state"), core::qos::kSensor),
        joint_(probe_, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor),
        target_(probe_, core::dds_topic_name("controller/target"), core::qos::kCommand),
        model_(probe_, core::dds_topic_name("trainer/model"), core::qos::kLatched),
        commands(probe_, "musashi/joint_command", core::qos::kCommand.with_depth(5000)),
        status(probe_, "controller/status", core::qos::kSensor.with_depth(5000)),
        diagnostics(probe_, "diagnostics", core::qos::kEvent.with_depth(1000)),
        e_stop_(probe_, "controller/e_stop"),
        rearm_(probe_, "controller/rearm"),
        node(core::make_node<ControllerNode>(node_context_, core::NodeOptions{"controller", params(std::move(overrides))})) {}

  /// Configures and activates, and waits for every endpoint to match.
  void bring_up() {
    const auto configured = node->trigger(core::Transition::Configure);
    ASSERT_TRUE(configured.succeeded()) << configured.reason;
    ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
    ASSERT_TRUE(commands.wait_matched()) << "joint_command not discovered within 10 s";
    ASSERT_TRUE(status.wait_matched()) << "controller/status not discovered within 10 s";
    ASSERT_TRUE(eventually([&] {
      return vehicle_.matched_subscriptions() > 0 && joint_.matched_subscriptions() > 0 &&
             clock_.matched_subscriptions() > 0 && target_.matched_subscriptions() > 0 &&
             model_.matched_subscriptions() > 0;
    }, test::kDiscoveryTimeout)) << "the node's subscriptions not discovered within 10 s";
  }

  /// Moves sim time on by @p ns and waits until the node has seen it.
  bool advance(std::int64_t ns = kStepNs) {
    now_ns_ += ns;
    rosgraph_msgs::msg::Clock c;
    c.clock(core::to_time_msg(now_ns_));
    return eventually([&] {
      clock_.publish(c);
      return node->now_ns() == now_ns_;
    });
  }

  /// One car step: the speed follows the newest joint command; then the sensors are published
  /// stamped with the current sim time (vehicle/state only if @p vehicle).
  void step(bool vehicle = true, bool valid = true) {
    ASSERT_TRUE(advance()) << "the node did not follow the clock to " << now_s();
    const std::vector<JointCommand> sent = commands.samples();
    const double u = sent.empty() ? kUMinDeg : sent.back().position_deg().at(0);
    speed_kmh_ += kStepS * (0.4 * std::max(0.0, u - kContactDeg) - speed_kmh_) / 2.0;
    if (vehicle) {
      ddc_msgs::msg::VehicleState v;
      v.stamp(core::to_time_msg(now_ns_));
      v.speed_kmh(speed_kmh_);
      v.valid(valid);
      vehicle_.publish(v);
      last_vehicle_s_ = now_s();
    }
    ddc_msgs::msg::JointState j;
    j.stamp(core::to_time_msg(now_ns_));
    j.names({"ankle_pitch"});
    j.position_deg({u});
    j.velocity_dps({0.0});
    j.position_from_muscles_deg({u});
    joint_.publish(j);
  }
  void run_for(double seconds, bool vehicle = true) {
    const int steps = static_cast<int>(std::lround(seconds / kStepS));
    for (int i = 0; i < steps && !testing::Test::HasFatalFailure(); ++i) step(vehicle);
  }

  Trigger_Response e_stop() { return e_stop_.call(Trigger_Request(), kCallTimeout); }
  Trigger_Response rearm() { return rearm_.call(Trigger_Request(), kCallTimeout); }
  void publish_target(std::uint8_t profile, std::vector<double> values) {
    ddc_msgs::msg::ControllerTarget t;
    t.stamp(core::to_time_msg(now_ns_));
    t.profile(profile);
    t.values(std::move(values));
    target_.publish(t);
  }
  void publish_model(const ddc_msgs::msg::TrainerModel& m) { model_.publish(m); }

  /// Commands (stamp, position) stamped after @p after_s.
  std::vector<std::pair<double, double>> commands_after(double after_s) {
    std::vector<std::pair<double, double>> out;
    for (const JointCommand& c : commands.samples()) {
      if (stamp_s(c.stamp()) > after_s + 1e-9) out.emplace_back(stamp_s(c.stamp()), c.position_deg().at(0));
    }
    return out;
  }
  /// Stamp of the first joint command after @p after_s at u_min [s], 0 if there is none.
  double released_at(double after_s) {
    for (const auto& [t, u] : commands_after(after_s)) {
      if (u == kUMinDeg) return t;
    }
    return 0.0;
  }
  std::vector<ControllerStatus> status_after(double after_s) {
    std::vector<ControllerStatus> out;
    for (const ControllerStatus& s : status.samples()) {
      if (stamp_s(s.stamp()) > after_s + 1e-9) out.push_back(s);
    }
    return out;
  }
  /// Waits until a command stamped after @p after_s satisfies @p match (the last one is in flight).
  bool command_seen(double after_s, const std::function<bool(double)>& match) {
    return eventually([&] {
      for (const auto& [t, u] : commands_after(after_s)) {
        if (match(u)) return true;
      }
      return false;
    });
  }

  double now_s() const { return static_cast<double>(now_ns_) * 1e-9; }
  double last_vehicle_s() const { return last_vehicle_s_; }
  double speed_kmh() const { return speed_kmh_; }

 private:
  std::shared_ptr<core::Context> node_context_;
  std::shared_ptr<core::Context> probe_;
  core::Publisher<rosgraph_msgs::msg::Clock> clock_;
  core::Publisher<ddc_msgs::msg::VehicleState> vehicle_;
  core::Publisher<ddc_msgs::msg::JointState> joint_;
  core::Publisher<ddc_msgs::msg::ControllerTarget> target_;
  core::Publisher<ddc_msgs::msg::TrainerModel> model_;

 public:
  Collector<JointCommand> commands;
  Collector<ControllerStatus> status;
  Collector<DiagnosticArray> diagnostics;

 private:
  core::Client<Trigger_Request, Trigger_Response> e_stop_;
  core::Client<Trigger_Request, Trigger_Response> rearm_;
  std::int64_t now_ns_ = 1'000'000'000;  // sim time starts at 1 s
  double speed_kmh_ = 0;
  double last_vehicle_s_ = 0;

 public:
  std::shared_ptr<ControllerNode> node;
};

std::vector<core::ParameterOverride> driving(std::vector<core::ParameterOverride> extra = {}) {
  std::vector<core::ParameterOverride> p = {param("mode", std::string("pid1")), param("target_kmh", kTargetKmh)};
  p.insert(p.end(), extra.begin(), extra.end());
  return p;
}

TEST(ControllerNode, WalksTheLifecycleAndPublishesOnlyWhileActive) {
  Rig rig(kLifecycleDomain, driving({param("arm_on_activate", true)}));
  EXPECT_EQ(rig.node->state(), core::State::Unconfigured);
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ASSERT_TRUE(rig.node->trigger(core::Transition::Configure).succeeded());
    EXPECT_EQ(rig.node->state(), core::State::Inactive);
    ASSERT_TRUE(rig.commands.wait_matched());
    ASSERT_TRUE(rig.status.wait_matched());
    const double inactive_from = rig.now_s();
    rig.run_for(1.0);
    EXPECT_TRUE(rig.commands_after(inactive_from).empty()) << "joint_command while inactive";
    EXPECT_TRUE(rig.status_after(inactive_from).empty()) << "status while inactive";

    ASSERT_TRUE(rig.node->trigger(core::Transition::Activate).succeeded());
    EXPECT_EQ(rig.node->state(), core::State::Active);
    const double active_from = rig.now_s();
    rig.run_for(1.0);
    EXPECT_TRUE(eventually([&] { return rig.status_after(active_from).size() >= 4; }))
        << "no status at 5 Hz while active";
    EXPECT_TRUE(rig.command_seen(active_from, [](double) { return true; })) << "no joint_command while active";

    ASSERT_TRUE(rig.node->trigger(core::Transition::Deactivate).succeeded());
    std::this_thread::sleep_for(50ms);  // samples already on the wire
    const double deactivated_at = rig.now_s();
    rig.run_for(1.0);
    EXPECT_TRUE(rig.commands_after(deactivated_at).empty()) << "joint_command after deactivate";
    EXPECT_TRUE(rig.status_after(deactivated_at).empty()) << "status after deactivate";
    ASSERT_TRUE(rig.node->trigger(core::Transition::Cleanup).succeeded());
    EXPECT_EQ(rig.node->state(), core::State::Unconfigured);
  }
  EXPECT_TRUE(rig.node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
  EXPECT_EQ(rig.node->state(), core::State::Finalized);
}

TEST(ControllerNode, ConfigureFailsNamingTheBadParameterOrFile) {
  Rig rig(kConfigureDomain, {});
  const auto reason_for = [&](core::Parameter bad) {
    const core::SetResult set = rig.node->parameters().set({bad});
    EXPECT_TRUE(set.successful) << set.reason;
    const core::TransitionResult r = rig.node->trigger(core::Transition::Configure);
    EXPECT_FALSE(r.succeeded());
    EXPECT_EQ(rig.node->state(), core::State::Unconfigured);
    return r.reason;
  };
  const std::string corrupt = testing::TempDir() + "/controller_corrupt.ddcnet";
  {
    std::string bytes = ddcnet::serialize_model(train_tiny_model());
    bytes[bytes.size() / 2] ^= 0x5A;
    std::ofstream(corrupt, std::ios::binary) << bytes;
  }
  const std::string corrupt_reason = reason_for({"model_file", corrupt});
  EXPECT_NE(corrupt_reason.find(corrupt), std::string::npos) << corrupt_reason;
  EXPECT_NE(reason_for({"model_file", std::string("/nonexistent/m.ddcnet")}).find("/nonexistent/m.ddcnet"),
            std::string::npos);
  ASSERT_TRUE(rig.node->parameters().set({{"model_file", std::string()}}).successful);
  EXPECT_NE(reason_for({"u_min_deg", 50.0}).find("u_min_deg = 50"), std::string::npos) << "u_min_deg >= u_max_deg";
  ASSERT_TRUE(rig.node->parameters().set({{"u_min_deg", 0.0}}).successful);
  // A bad mode is refused when it is set, with the reason.
  const core::SetResult mode = rig.node->parameters().set({{"mode", std::string("cruise")}});
  EXPECT_FALSE(mode.successful);
  EXPECT_NE(mode.reason.find("mode = 'cruise'"), std::string::npos) << mode.reason;
  std::remove(corrupt.c_str());

  const auto ok = rig.node->trigger(core::Transition::Configure);
  EXPECT_TRUE(ok.succeeded()) << ok.reason;
  const core::SetResult gain = rig.node->parameters().set({{"pid1.kp", 1.0}});
  EXPECT_FALSE(gain.successful) << "gains are read at configure";
  EXPECT_NE(gain.reason.find("pid1.kp: read at configure"), std::string::npos) << gain.reason;

  // From a parameter file (no set to refuse it), configure names it.
  auto file_node = core::make_node<ControllerNode>(
      test::loopback_context(kConfigureDomain, "file"),
      core::NodeOptions{"controller_file", params({param("mode", std::string("cruise"))})});
  const core::TransitionResult from_file = file_node->trigger(core::Transition::Configure);
  EXPECT_FALSE(from_file.succeeded());
  EXPECT_NE(from_file.reason.find("mode = 'cruise'"), std::string::npos) << from_file.reason;
  EXPECT_EQ(file_node->state(), core::State::Unconfigured);
}

TEST(ControllerNode, ReleasesOnStaleVehicleStateAndStaysReleasedUntilRearm) {
  Rig rig(kStaleDomain, driving({param("arm_on_activate", true)}));
  rig.bring_up();
  const double start_s = rig.now_s();
  rig.run_for(2.0);
  // pid1 presses (above the pedal contact) while the car is below the target.
  ASSERT_TRUE(rig.command_seen(start_s, [](double u) { return u > kContactDeg; })) << "pid1 did not press";
  ASSERT_LT(rig.speed_kmh(), kTargetKmh);
  const double pressed = rig.commands.samples().back().position_deg().at(0);
  // From 30° the 200 deg/s ramp takes 0.15 s, so the bound below leaves 0.03 s for detection.
  ASSERT_LE(pressed, 30.0) << "the scenario needs a moderate command";

  // vehicle/state stops; clock and joint_state go on.
  rig.run_for(1.0, /*vehicle=*/false);
  const double last_s = rig.last_vehicle_s();
  ASSERT_TRUE(rig.command_seen(last_s, [](double u) { return u == kUMinDeg; })) << "never released to u_min";
  const double reached_s = rig.released_at(last_s);
  std::cout << "[ measured ] last vehicle/state " << last_s << " s, u_min reached " << reached_s << " s (+"
            << reached_s - last_s << " s) from " << pressed << " deg\n";
  EXPECT_LE(reached_s, last_s + kStaleTimeoutS + kControlPeriodS + 1e-6);
  EXPECT_GT(reached_s, last_s + kStaleTimeoutS) << "released before the timeout";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::ERROR, "vehicle/state stale");
  })) << "no ERROR diagnostic naming the stale vehicle/state";

  // Re-arm is refused while it is stale.
  const Trigger_Response refused = rig.rearm();
  EXPECT_FALSE(refused.success());
  EXPECT_NE(refused.message().find("vehicle/state stale"), std::string::npos) << refused.message();

  // vehicle/state resumes: still released, only u_min goes out.
  const double resumed_s = rig.now_s();
  rig.run_for(1.0);
  const auto after = rig.commands_after(resumed_s);
  ASSERT_GE(after.size(), 4u) << "u_min is still sent at the control rate";
  for (const auto& [t, u] : after) EXPECT_EQ(u, kUMinDeg) << "pressed again at " << t << " s without a re-arm";

  const Trigger_Response armed = rig.rearm();
  EXPECT_TRUE(armed.success()) << armed.message();
  const double rearmed_s = rig.now_s();
  rig.run_for(1.0);
  EXPECT_TRUE(rig.command_seen(rearmed_s, [](double u) { return u > kContactDeg; })) << "no pressing after rearm";
}

TEST(ControllerNode, AFreshNodeWithValidDataSendsOnlyUMinUntilRearmed) {
  Rig rig(kColdStartDomain, driving());  // arm_on_activate false: the shipped value
  rig.bring_up();
  const double start_s = rig.now_s();
  rig.run_for(2.0);
  ASSERT_TRUE(eventually([&] { return rig.commands_after(start_s).size() >= 9; })) << "no commands at 5 Hz";
  for (const auto& [t, u] : rig.commands_after(start_s)) EXPECT_EQ(u, kUMinDeg) << "pressed at " << t << " s";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::WARN, "disarmed");
  })) << "no WARN diagnostic saying it is disarmed";

  const Trigger_Response armed = rig.rearm();
  ASSERT_TRUE(armed.success()) << armed.message();
  const double rearmed_s = rig.now_s();
  rig.run_for(1.0);
  EXPECT_TRUE(rig.command_seen(rearmed_s, [](double u) { return u > kContactDeg; }));
}

TEST(ControllerNode, EStopReleasesAndLatches) {
  Rig rig(kEStopDomain, driving({param("arm_on_activate", true)}));
  rig.bring_up();
  rig.run_for(1.0);
  ASSERT_TRUE(rig.command_seen(0.0, [](double u) { return u > kContactDeg; }));
  const Trigger_Response stopped = rig.e_stop();
  EXPECT_TRUE(stopped.success()) << stopped.message();
  const double stopped_s = rig.now_s();
  rig.run_for(1.0);
  ASSERT_TRUE(rig.command_seen(stopped_s - 1e-3, [](double u) { return u == kUMinDeg; }));
  const auto after = rig.commands_after(stopped_s + 0.3);  // 0.3 s: the ramp is over
  ASSERT_FALSE(after.empty());
  for (const auto& [t, u] : after) EXPECT_EQ(u, kUMinDeg) << "pressed at " << t << " s after the e-stop";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) { return has_status(a, Level::ERROR, "e-stop"); }));
  EXPECT_TRUE(rig.rearm().success());
}

TEST(ControllerNode, DeactivatingWhilePressingLeavesAReleasedCommandLast) {
  // The muscle adapter holds the last joint command it got: a controller that stops while
  // pressing must not leave the pedal pressed.
  Rig rig(kDeactivateDomain, driving({param("arm_on_activate", true)}));
  rig.bring_up();
  rig.run_for(1.0);
  ASSERT_TRUE(rig.command_seen(0.0, [](double u) { return u > kContactDeg; })) << "not pressing";
  ASSERT_TRUE(rig.node->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(eventually([&] {
    const auto all = rig.commands_after(0.0);
    return !all.empty() && all.back().second == kUMinDeg;
  })) << "the last joint command after deactivate is not u_min";
  const std::size_t n = rig.commands_after(0.0).size();
  rig.run_for(1.0);
  EXPECT_EQ(rig.commands_after(0.0).size(), n) << "nothing more once inactive";
}

TEST(ControllerNode, RefusesDdcWithoutAModelThenRunsTheModelFromTrainerModel) {
  Rig rig(kModelDomain, driving({param("arm_on_activate", true)}));
  rig.bring_up();
  rig.run_for(0.4);
  const core::SetResult refused = rig.node->parameters().set({{"mode", std::string("ddc")}});
  EXPECT_FALSE(refused.successful);
  EXPECT_NE(refused.reason.find("no model loaded"), std::string::npos) << refused.reason;
  EXPECT_EQ(rig.node->get<std::string>("mode"), "pid1");

  const ddcnet::Model model = train_tiny_model();
  const std::string bytes = ddcnet::serialize_model(model);
  rig.publish_model(model_message(bytes, 1, ddcnet::fnv1a64(bytes)));
  ASSERT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    for (const auto& s : a.status()) {
      if (s.name() == "controller" && test::diagnostic_value(s, "model").find("trainer/model version 1") == 0) return true;
    }
    return false;
  }, 10s)) << "the model was not picked up";
  const core::SetResult accepted = rig.node->parameters().set({{"mode", std::string("ddc")}});
  ASSERT_TRUE(accepted.successful) << accepted.reason;

  const double ddc_from = rig.now_s();
  rig.run_for(20.4);  // ~100 ticks
  ASSERT_TRUE(eventually([&] { return rig.status_after(ddc_from + 20.0).size() >= 1; }));
  std::vector<double> solve_us;
  for (const ControllerStatus& s : rig.status_after(ddc_from)) {
    ASSERT_EQ(s.mode(), "ddc");
    ASSERT_EQ(s.predicted_kmh().size(), static_cast<std::size_t>(kHorizon));
    EXPECT_GE(s.command_deg(), 0.0);
    EXPECT_LE(s.command_deg(), 50.0);
    solve_us.push_back(s.solve_time_us());
  }
  ASSERT_GE(solve_us.size(), 90u) << "status is best effort, but loopback loses almost nothing";
  std::sort(solve_us.begin(), solve_us.end());
  std::cout << "[ measured ] ddc step in the running node over " << solve_us.size() << " ticks (N = " << kHorizon
            << ", hidden {80, 50, 20}): median " << solve_us[solve_us.size() / 2] << " us, max " << solve_us.back() << " us\n";
  EXPECT_GT(solve_us.front(), 0.0) << "solve_time_us is measured";

  // A model whose checksum does not match is refused with a WARN; ddc keeps its model.
  rig.publish_model(model_message(bytes, 2, ddcnet::fnv1a64(bytes) ^ 1));
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::WARN, "trainer/model version 2 rejected") && has_status(a, Level::WARN, "checksum");
  })) << "no WARN about the bad checksum";
  // Garbage with a matching checksum fails to deserialize: refused the same way.
  const std::string garbage = "not a model";
  rig.publish_model(model_message(garbage, 3, ddcnet::fnv1a64(garbage)));
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::WARN, "trainer/model version 3 rejected");
  })) << "no WARN about the undecodable model";
  const double after_bad = rig.now_s();
  rig.run_for(1.0);
  ASSERT_TRUE(eventually([&] { return rig.status_after(after_bad).size() >= 4; }));
  for (const ControllerStatus& s : rig.status_after(after_bad)) {
    EXPECT_EQ(s.mode(), "ddc");
    EXPECT_EQ(s.predicted_kmh().size(), static_cast<std::size_t>(kHorizon)) << "the old model runs on";
  }
}

TEST(ControllerNode, FollowsARampTargetFromControllerTarget) {
  Rig rig(kTargetDomain, driving({param("arm_on_activate", true)}));
  rig.bring_up();
  rig.run_for(0.4);
  const double ramp_start_s = rig.now_s();
  rig.publish_target(2, {0.0, 4.0, 2.0});  // 0 → 4 km/h in 2 s from now
  rig.run_for(3.0);
  ASSERT_TRUE(eventually([&] { return rig.status_after(ramp_start_s + 2.6).size() >= 1; }));
  int on_ramp = 0;
  for (const ControllerStatus& s : rig.status_after(ramp_start_s + 0.5)) {
    // The target of a tick is the profile at the tick the command takes effect (t + 0.2 s).
    const double t = stamp_s(s.stamp()) + kControlPeriodS - ramp_start_s;
    EXPECT_NEAR(s.target_kmh(), std::min(4.0, 2.0 * t), 1e-6) << "at t = " << t << " s of the ramp";
    ++on_ramp;
  }
  EXPECT_GE(on_ramp, 10);
  // A malformed profile is refused with a WARN and the ramp stays.
  rig.publish_target(1, {1.0, 5.0, 2.0});
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::WARN, "controller target rejected: target PROFILE_STEPS");
  }));
}

TEST(ControllerNode, ConfiguresFromTheShippedParameterFile) {
  auto context = test::loopback_context(kShippedFileDomain, "controller");
  auto node = core::make_node<ControllerNode>(
      context, core::NodeOptions{"controller", core::load_parameter_file(config("controller.yaml"), "controller")});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter of the node";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
  EXPECT_EQ(node->get<std::string>("mode"), "idle");
  EXPECT_FALSE(node->get<bool>("arm_on_activate")) << "the shipped file must not auto-arm";
}

// --- mode scheduled ------------------------------------------------------------------------

constexpr double kShortBudgetS = 8.0;

/// Mode scheduled with short dwells and an 8 s budget, so the test sees several segments and
/// the end of the budget.
std::vector<core::ParameterOverride> scheduled(std::vector<core::ParameterOverride> extra = {}) {
  std::vector<core::ParameterOverride> p = {
      param("mode", std::string("scheduled")), param("arm_on_activate", true),
      param("schedule.dwell_min_s", 1.0),      param("schedule.dwell_max_s", 2.0),
      param("schedule.dwell_per_kmh_s", 0.1),  param("schedule.rest_s", 1.0),
      param("schedule.budget_s", kShortBudgetS), param("schedule.seed", std::int64_t{5})};
  p.insert(p.end(), extra.begin(), extra.end());
  return p;
}

/// The schedule those parameters make (the shipped levels).
std::vector<control::TargetSegment> short_schedule() {
  control::TargetScheduleParams p;
  p.dwell_min_s = 1.0;
  p.dwell_max_s = 2.0;
  p.dwell_per_kmh_s = 0.1;
  p.rest_s = 1.0;
  p.budget_s = kShortBudgetS;
  p.seed = 5;
  return control::make_target_schedule(p);
}

double schedule_target(const std::vector<control::TargetSegment>& segments, double elapsed_s) {
  for (const control::TargetSegment& s : segments) {
    if (elapsed_s >= s.start_s && elapsed_s < s.end_s) return s.target_kmh;
  }
  return segments.back().target_kmh;
}

/// Stamp [ns] of the first joint command after @p after_s that left u_min: the schedule's
/// first step (the Random rule starts from random.initial_deg = 12 deg, and before it only
/// u_min goes out). From the commands (reliable), not the status (best effort). -1 if none.
std::int64_t first_step_ns(Rig& rig, double after_s) {
  for (const JointCommand& c : rig.commands.samples()) {
    if (stamp_s(c.stamp()) > after_s + 1e-9 && c.position_deg().at(0) > kUMinDeg) return core::from_time_msg(c.stamp());
  }
  return -1;
}

/// Seconds from @p from_ns to a status's stamp, from the integer stamps (exact for ticks on
/// the same ns; a difference of two products ns · 1e-9 may be contracted into an FMA and come
/// out as -4e-17 instead of 0).
double elapsed_s(const ControllerStatus& s, std::int64_t from_ns) {
  return static_cast<double>(core::from_time_msg(s.stamp()) - from_ns) * 1e-9;
}

TEST(ControllerNode, ScheduledExploresAlongTheScheduleAndGoesIdleAfterTheBudget) {
  const std::vector<control::TargetSegment> segments = short_schedule();
  ASSERT_GE(segments.size(), 4u) << "a meaningful schedule";
  Rig rig(kScheduledDomain, scheduled());
  rig.bring_up();
  const double start_s = rig.now_s();
  rig.run_for(kShortBudgetS + 1.6);
  ASSERT_TRUE(eventually([&] { return rig.status_after(rig.now_s() - 0.3).size() >= 1; }));

  const std::vector<ControllerStatus> statuses = rig.status_after(start_s);
  const std::int64_t t0_ns = first_step_ns(rig, start_s);
  ASSERT_GT(t0_ns, 0) << "mode scheduled never commanded";
  const double t0 = static_cast<double>(t0_ns) * 1e-9;
  int steps = 0;
  int idle_after = 0;
  std::set<double> targets;
  for (const ControllerStatus& s : statuses) {
    const double elapsed = elapsed_s(s, t0_ns);
    if (elapsed < 0) continue;
    if (elapsed < kShortBudgetS - 1e-6) {
      ASSERT_EQ(s.mode(), "scheduled") << "at " << elapsed << " s of the schedule";
      EXPECT_EQ(s.target_kmh(), schedule_target(segments, elapsed)) << "at " << elapsed << " s of the schedule";
      EXPECT_GE(s.command_deg(), 0.0);
      EXPECT_LE(s.command_deg(), 50.0);
      targets.insert(s.target_kmh());
      ++steps;
    } else {
      EXPECT_EQ(s.mode(), "idle") << "still exploring " << elapsed << " s after the schedule's start";
      ++idle_after;
    }
  }
  std::cout << "[ measured ] scheduled: " << steps << " ticks in the " << kShortBudgetS << " s budget, "
            << targets.size() << " distinct targets, then " << idle_after << " idle ticks\n";
  EXPECT_GE(steps, 36) << "40 ticks in 8 s at 5 Hz (status is best effort)";
  EXPECT_LE(steps, 40) << "no tick beyond the budget";
  EXPECT_GE(targets.size(), 3u) << "standstill and several levels";
  EXPECT_GE(idle_after, 5);
  // The pedal is released through the ramp: only u_min once it is over (0.25 s from 50 deg).
  ASSERT_TRUE(rig.command_seen(t0 + kShortBudgetS - 1e-6, [](double u) { return u == kUMinDeg; }));
  const auto released = rig.commands_after(t0 + kShortBudgetS + 0.3);
  ASSERT_FALSE(released.empty());
  for (const auto& [t, u] : released) EXPECT_EQ(u, kUMinDeg) << "pressed at " << t << " s after the budget";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    for (const auto& s : a.status()) {
      if (s.name() == "controller" && test::diagnostic_value(s, "mode") == "idle" && s.level() == Level::OK) return true;
    }
    return false;
  })) << "diagnostics do not say idle";

  // Setting mode scheduled again starts another round from the schedule's start.
  const core::SetResult again = rig.node->parameters().set({{"mode", std::string("scheduled")}});
  ASSERT_TRUE(again.successful) << again.reason;
  const double again_s = rig.now_s();
  rig.run_for(1.0);
  ASSERT_TRUE(eventually([&] { return rig.status_after(again_s + 0.7).size() >= 1; }));
  const std::vector<ControllerStatus> second = rig.status_after(again_s);
  const std::int64_t t1_ns = first_step_ns(rig, again_s);
  ASSERT_GT(t1_ns, 0) << "the second round did not start";
  int second_steps = 0;
  for (const ControllerStatus& s : second) {
    if (elapsed_s(s, t1_ns) < 0) continue;
    EXPECT_EQ(s.mode(), "scheduled");
    EXPECT_EQ(s.target_kmh(), schedule_target(segments, elapsed_s(s, t1_ns)));
    ++second_steps;
  }
  EXPECT_GE(second_steps, 3);
}

TEST(ControllerNode, ScheduledIsReleasedOnStaleDataAndOnEStop) {
  Rig rig(kScheduledSafetyDomain, {param("mode", std::string("scheduled")), param("arm_on_activate", true)});
  rig.bring_up();  // the shipped schedule: 60 s, longer than this test
  const double start_s = rig.now_s();
  rig.run_for(2.0);
  ASSERT_TRUE(rig.command_seen(start_s, [](double u) { return u > kUMinDeg; })) << "not exploring";

  // vehicle/state stops: released to u_min within the stale timeout and one control period.
  rig.run_for(1.0, /*vehicle=*/false);
  const double last_s = rig.last_vehicle_s();
  ASSERT_TRUE(rig.command_seen(last_s, [](double u) { return u == kUMinDeg; })) << "never released to u_min";
  const double reached_s = rig.released_at(last_s);
  EXPECT_GT(reached_s, last_s + kStaleTimeoutS) << "released before the timeout";
  EXPECT_LE(reached_s, last_s + kStaleTimeoutS + kControlPeriodS + 1e-6);
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_status(a, Level::ERROR, "vehicle/state stale");
  }));
  const double resumed_s = rig.now_s();
  rig.run_for(1.0);
  for (const auto& [t, u] : rig.commands_after(resumed_s)) EXPECT_EQ(u, kUMinDeg) << "pressed at " << t << " s";

  // Re-armed: exploring again; then the e-stop releases it.
  ASSERT_TRUE(rig.rearm().success());
  const double rearmed_s = rig.now_s();
  rig.run_for(1.0);
  ASSERT_TRUE(rig.command_seen(rearmed_s, [](double u) { return u > kUMinDeg; })) << "no exploring after rearm";
  ASSERT_TRUE(rig.e_stop().success());
  const double stopped_s = rig.now_s();
  rig.run_for(1.0);
  const auto after = rig.commands_after(stopped_s + 0.3);
  ASSERT_FALSE(after.empty());
  for (const auto& [t, u] : after) EXPECT_EQ(u, kUMinDeg) << "pressed at " << t << " s after the e-stop";
  for (const ControllerStatus& s : rig.status_after(stopped_s + 0.3)) {
    EXPECT_EQ(s.mode(), "scheduled") << "a release is not a mode change";
    EXPECT_EQ(s.command_deg(), kUMinDeg);
  }
}

TEST(ControllerNode, ScheduledConfigureFailsNamingABadScheduleParameter) {
  Rig rig(kScheduledConfigureDomain, scheduled({param("schedule.dwell_min_s", 7.0)}));  // > dwell_max_s 2
  const core::TransitionResult r = rig.node->trigger(core::Transition::Configure);
  EXPECT_FALSE(r.succeeded());
  EXPECT_EQ(rig.node->state(), core::State::Unconfigured);
  EXPECT_NE(r.reason.find("schedule.dwell_min_s"), std::string::npos) << r.reason;
  ASSERT_TRUE(rig.node->parameters().set({{"schedule.dwell_min_s", 1.0}}).successful);
  const core::SetResult high = rig.node->parameters().set({{"schedule.levels_kmh", std::vector<double>{0.0, 30.0}}});
  ASSERT_TRUE(high.successful) << high.reason;
  const core::TransitionResult above = rig.node->trigger(core::Transition::Configure);
  EXPECT_FALSE(above.succeeded());
  EXPECT_NE(above.reason.find("schedule.levels_kmh[1]"), std::string::npos) << above.reason;
  ASSERT_TRUE(rig.node->parameters().set({{"schedule.levels_kmh", std::vector<double>{0.0, 5.0}}}).successful);
  const core::TransitionResult ok = rig.node->trigger(core::Transition::Configure);
  EXPECT_TRUE(ok.succeeded()) << ok.reason;
}

// --- ensembles (beyond the paper, issue 7 item 5) --------------------------------------------

/// @p members tiny DDC-Nets on tiny_stream() with seeds 21, 22, … (ddcnet::train_ensemble).
ddcnet::Ensemble train_tiny_ensemble(int members) {
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.hidden = {80, 50, 20};
  ddcnet::TrainOptions options;
  options.epochs = 3;
  options.seed = 21;
  options.dataset_id = "synthetic first-order car";
  return ddcnet::make_ensemble(ddcnet::train_ensemble(tiny_stream(), shape, options, members));
}

bool model_text_is(const DiagnosticArray& a, const std::string& prefix, const std::string& contains) {
  for (const auto& s : a.status()) {
    if (s.name() != "controller") continue;
    const std::string model = test::diagnostic_value(s, "model");
    if (model.rfind(prefix, 0) == 0 && model.find(contains) != std::string::npos) return true;
  }
  return false;
}

TEST(ControllerNode, AnEnsembleModelFileDrivesDdcModeAndTrainerModelMaySwapInAnother) {
  const std::string file = testing::TempDir() + "/controller_ensemble_it.ddcnet";
  ddcnet::save_ensemble(train_tiny_ensemble(3), file);
  Rig rig(kEnsembleDomain, {param("mode", std::string("ddc")), param("target_kmh", kTargetKmh),
                            param("arm_on_activate", true), param("model_file", file)});
  rig.bring_up();
  if (testing::Test::HasFatalFailure()) return;
  rig.run_for(0.4);  // fresh data: the fault-free, armed loop steps from here on
  const double ddc_from = rig.now_s();
  rig.run_for(4.0);  // ~20 control ticks
  ASSERT_TRUE(eventually([&] { return rig.status_after(ddc_from + 3.6).size() >= 1; }));
  const std::vector<ControllerStatus> statuses = rig.status_after(ddc_from);
  ASSERT_GE(statuses.size(), 10u);
  bool pressed = false;
  for (const ControllerStatus& s : statuses) {
    ASSERT_EQ(s.mode(), "ddc");
    ASSERT_EQ(s.predicted_kmh().size(), static_cast<std::size_t>(kHorizon));
    EXPECT_GE(s.command_deg(), 0.0);
    EXPECT_LE(s.command_deg(), 50.0);
    pressed = pressed || s.command_deg() > kUMinDeg;
  }
  EXPECT_TRUE(pressed) << "ddc never pressed the pedal towards " << kTargetKmh << " km/h";
  EXPECT_TRUE(rig.command_seen(ddc_from, [](double) { return true; })) << "no joint_command in ddc mode";
  EXPECT_TRUE(rig.diagnostics.wait_for([&](const DiagnosticArray& a) {
    return model_text_is(a, file, "(ensemble of 3 members)");
  }, 10s)) << "the diagnostics' model text does not name the member count";

  // An ensemble on trainer/model replaces it between ticks.
  const std::string bytes = ddcnet::serialize_ensemble(train_tiny_ensemble(2));
  rig.publish_model(model_message(bytes, 1, ddcnet::fnv1a64(bytes)));
  ASSERT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return model_text_is(a, "trainer/model version 1", "(ensemble of 2 members)");
  }, 10s)) << "the ensemble on trainer/model was not picked up";
  const double swapped = rig.now_s();
  rig.run_for(1.0);
  ASSERT_TRUE(eventually([&] { return rig.status_after(swapped).size() >= 4; }));
  for (const ControllerStatus& s : rig.status_after(swapped)) {
    EXPECT_EQ(s.mode(), "ddc");
    EXPECT_EQ(s.predicted_kmh().size(), static_cast<std::size_t>(kHorizon));
  }
  std::remove(file.c_str());
}

/// The controller's status in @p a, if any.
const diagnostic_msgs::msg::DiagnosticStatus* controller_status(const DiagnosticArray& a) {
  for (const auto& s : a.status()) {
    if (s.name() == "controller") return &s;
  }
  return nullptr;
}

// Issue 12: with a trust gate whose bound every real uncertainty exceeds, the node's status
// says the gate is closed with the spread and uncertainty it measured, the diagnostics turn
// WARN and say so; the online adaptation reports what it did.
TEST(ControllerNode, TrustGateStateAndEnsembleSpreadAreInStatusAndDiagnostics) {
  namespace StatusConst = ddc_msgs::msg::ControllerStatus_Constants;
  const std::string file = testing::TempDir() + "/controller_trust_it.ddcnet";
  ddcnet::save_ensemble(train_tiny_ensemble(3), file);
  Rig rig(kTrustDomain, {param("mode", std::string("ddc")), param("target_kmh", kTargetKmh),
                         param("arm_on_activate", true), param("model_file", file),
                         param("ddc.trust.enabled", true), param("ddc.trust.close_above_kmh", 2e-6),
                         param("ddc.trust.open_below_kmh", 1e-6), param("ddc.adapt.enabled", true)});
  rig.bring_up();
  if (testing::Test::HasFatalFailure()) return;
  rig.run_for(0.4);
  const double ddc_from = rig.now_s();
  rig.run_for(8.0);  // 40 control ticks: the gate closes, adaptation gets its first rows
  ASSERT_TRUE(eventually([&] { return rig.status_after(ddc_from + 7.6).size() >= 1; }));
  int closed = 0;
  double max_spread = 0;
  for (const ControllerStatus& s : rig.status_after(ddc_from)) {
    ASSERT_EQ(s.mode(), "ddc");
    EXPECT_NE(s.trust_gate(), StatusConst::TRUST_OFF);
    max_spread = std::max(max_spread, s.spread_kmh());
    if (s.trust_gate() == StatusConst::TRUST_CLOSED) {
      ++closed;
      EXPECT_GT(s.uncertainty_kmh(), 0.0);
      EXPECT_GE(s.fallback_weight(), 0.0);
      EXPECT_LE(s.fallback_weight(), 1.0);
    }
  }
  EXPECT_GT(max_spread, 0.0) << "three members that were trained with different seeds never disagreed";
  EXPECT_GT(closed, 0) << "the gate never closed on controller/status";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    const auto* s = controller_status(a);
    return s != nullptr && s->level() == Level::WARN && s->message().find("trust gate closed") != std::string::npos &&
           test::diagnostic_value(*s, "trust_gate").rfind("closed", 0) == 0 &&
           test::diagnostic_value(*s, "trust_closed_fraction") != "n/a";
  }, 10s)) << "the diagnostics do not say the trust gate is closed";
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    const auto* s = controller_status(a);
    return s != nullptr && test::diagnostic_value(*s, "adaptation").find("updates accepted") != std::string::npos;
  }, 10s)) << "the diagnostics do not report the online adaptation";
  std::remove(file.c_str());
}

TEST(ControllerNode, WithoutATrustGateStatusSaysOffAndCarriesTheSpread) {
  namespace StatusConst = ddc_msgs::msg::ControllerStatus_Constants;
  const std::string file = testing::TempDir() + "/controller_no_trust_it.ddcnet";
  ddcnet::save_ensemble(train_tiny_ensemble(3), file);
  Rig rig(kNoTrustDomain, {param("mode", std::string("ddc")), param("target_kmh", kTargetKmh),
                           param("arm_on_activate", true), param("model_file", file)});
  rig.bring_up();
  if (testing::Test::HasFatalFailure()) return;
  rig.run_for(0.4);
  const double ddc_from = rig.now_s();
  rig.run_for(2.0);
  ASSERT_TRUE(eventually([&] { return rig.status_after(ddc_from + 1.6).size() >= 1; }));
  double max_spread = 0;
  for (const ControllerStatus& s : rig.status_after(ddc_from)) {
    EXPECT_EQ(s.trust_gate(), StatusConst::TRUST_OFF);
    EXPECT_EQ(s.fallback_weight(), 0.0);
    max_spread = std::max(max_spread, s.spread_kmh());
  }
  EXPECT_GT(max_spread, 0.0);
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    const auto* s = controller_status(a);
    return s != nullptr && s->level() == Level::OK && test::diagnostic_value(*s, "trust_gate") == "off" &&
           test::diagnostic_value(*s, "adaptation") == "off";
  }, 10s)) << "the diagnostics do not say the gate and the adaptation are off";
  std::remove(file.c_str());
}

TEST(ControllerNode, ACorruptEnsembleFileFailsConfigureNamingTheFile) {
  const std::string file = testing::TempDir() + "/controller_corrupt_ensemble.ddcnet";
  std::string bytes = ddcnet::serialize_ensemble(train_tiny_ensemble(2));
  ASSERT_EQ(bytes.substr(0, 8), "DDCNETEN");
  Rig rig(kEnsembleConfigureDomain, {param("model_file", file)});
  const auto reason_with = [&](const std::string& content) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << content;
    const core::TransitionResult r = rig.node->trigger(core::Transition::Configure);
    EXPECT_FALSE(r.succeeded());
    EXPECT_EQ(rig.node->state(), core::State::Unconfigured);
    return r.reason;
  };
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x5A;
  const std::string corrupt = reason_with(flipped);
  EXPECT_NE(corrupt.find(file), std::string::npos) << corrupt;
  EXPECT_NE(corrupt.find("checksum"), std::string::npos) << corrupt;
  const std::string truncated = reason_with(bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(truncated.find(file), std::string::npos) << truncated;
  EXPECT_NE(truncated.find("truncated"), std::string::npos) << truncated;
  // The intact file configures: the failures above are the corruption's.
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  const core::TransitionResult ok = rig.node->trigger(core::Transition::Configure);
  EXPECT_TRUE(ok.succeeded()) << ok.reason;
  std::remove(file.c_str());
}

}  // namespace
// Issue 12 item 3 on the stack: mode active explores near active.targets_kmh where the loaded
// ensemble disagrees, reports its dwells in diagnostics, and goes idle after active.budget_s;
// with no ensemble it is refused.
TEST(ControllerNode, ActiveExploresNearTheTargetsWithTheLoadedEnsembleThenGoesIdle) {
  const std::string file = testing::TempDir() + "/controller_active_it.ddcnet";
  ddcnet::save_ensemble(train_tiny_ensemble(3), file);
  Rig rig(kActiveDomain, {param("mode", std::string("pid1")), param("target_kmh", kTargetKmh),
                          param("arm_on_activate", true), param("model_file", file),
                          param("active.targets_kmh", std::vector<double>{4.0}), param("active.dwell_s", 1.0),
                          param("active.budget_s", 3.0)});
  rig.bring_up();
  if (testing::Test::HasFatalFailure()) return;
  rig.run_for(0.4);
  const core::SetResult accepted = rig.node->parameters().set({{"mode", std::string("active")}});
  ASSERT_TRUE(accepted.successful) << accepted.reason;
  const double from = rig.now_s();
  rig.run_for(4.6);
  ASSERT_TRUE(eventually([&] { return rig.status_after(rig.now_s() - 0.3).size() >= 1; }));
  int active = 0, idle_after = 0;
  std::set<double> levels;
  for (const ControllerStatus& s : rig.status_after(from)) {
    if (s.mode() == "active") {
      ++active;
      EXPECT_GE(s.target_kmh(), 4.0 * 0.8 - 1e-9);
      EXPECT_LE(s.target_kmh(), 4.0 * 1.2 + 1e-9);
      EXPECT_GE(s.command_deg(), 0.0);
      EXPECT_LE(s.command_deg(), 50.0);
      levels.insert(s.target_kmh());
    } else if (active > 0) {
      EXPECT_EQ(s.mode(), "idle");
      ++idle_after;
    }
  }
  std::cout << "[ measured ] active: " << active << " ticks at " << levels.size() << " levels, then " << idle_after
            << " idle ticks\n";
  EXPECT_GE(active, 12) << "15 ticks in 3 s at 5 Hz (status is best effort)";
  EXPECT_LE(active, 15) << "no tick beyond active.budget_s";
  EXPECT_GE(idle_after, 3);
  EXPECT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    for (const auto& st : a.status()) {
      if (st.name() == "controller" && test::diagnostic_value(st, "active").find("dwells") != std::string::npos) return true;
    }
    return false;
  }, 10s)) << "the diagnostics never said where mode active went";

  // A single network cannot say where it is unsure: mode active is refused, naming why.
  const std::string bytes = ddcnet::serialize_model(train_tiny_ensemble(1).members().front());
  rig.publish_model(model_message(bytes, 1, ddcnet::fnv1a64(bytes)));
  ASSERT_TRUE(rig.diagnostics.wait_for([](const DiagnosticArray& a) {
    return model_text_is(a, "trainer/model version 1", "");
  }, 10s));
  const core::SetResult refused = rig.node->parameters().set({{"mode", std::string("active")}});
  EXPECT_FALSE(refused.successful);
  EXPECT_NE(refused.reason.find("ensemble of at least 2"), std::string::npos) << refused.reason;
  std::remove(file.c_str());
}

}  // namespace ddc::controller
