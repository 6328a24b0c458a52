// muscle_actuator_adapter over loopback DDS: joint_command → muscle_command with the table's
// lengths, muscle_state → joint_state; its lifecycle and its parameter and table checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/muscle_actuator_adapter/muscle_actuator_adapter_node.hpp"

namespace ddc::muscle {
namespace {

using namespace std::chrono_literals;
using test::Collector;
using JointCommand = ddc_msgs::msg::JointCommand;
using JointState = ddc_msgs::msg::JointState;
using MuscleCommand = ddc_msgs::msg::MuscleCommand;
using MuscleState = ddc_msgs::msg::MuscleState;
using DiagnosticArray = diagnostic_msgs::msg::DiagnosticArray;

// Domains 64–68 and 70 are this file's (no other test uses them).
constexpr int kCommandDomain = 64;
constexpr int kStateDomain = 65;
constexpr int kLifecycleDomain = 66;
constexpr int kTensionDomain = 67;
constexpr int kParameterDomain = 68;
constexpr int kShippedFileDomain = 70;

// A two-muscle table whose values are easy to check by hand; "ta" lengthens and "sol" shortens
// with plantar flexion. Pretension is subtracted from the table for the command.
constexpr const char* kTable =
    "muscles: [ta, sol]\n"
    "rows:\n"
    "  - [-20, 0.40, 0.30]\n"
    "  - [0, 0.41, 0.29]\n"
    "  - [55, 0.44, 0.25]\n";
const std::vector<double> kPretension = {0.001, 0.002};
const std::vector<double> kTensionLimit = {600.0, 650.0};

class TableFile {
 public:
  explicit TableFile(const std::string& text)
      : path_((std::filesystem::temp_directory_path() /
               ("mad_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                std::to_string(next_id_++) + ".yaml"))
                  .string()) {
    std::ofstream(path_) << text;
  }
  ~TableFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  static inline int next_id_ = 0;
  std::string path_;
};

using ddc::test::param;

std::shared_ptr<MuscleActuatorAdapterNode> make_adapter(std::shared_ptr<core::Context> context, const std::string& name,
                                                        const std::string& table_path,
                                                        std::vector<core::ParameterOverride> extra = {}) {
  std::vector<core::ParameterOverride> params = {param("table_file", table_path), param("pretension_m", kPretension),
                                                 param("tension_limit_n", kTensionLimit),
                                                 param("max_rate_dps", 10000.0), param("velocity_filter_tau_s", 0.0)};
  params.insert(params.end(), extra.begin(), extra.end());
  return core::make_node<MuscleActuatorAdapterNode>(std::move(context), core::NodeOptions{name, params});
}

builtin_interfaces::msg::Time wall_now() {
  return core::to_time_msg(std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
}

JointCommand joint_command(double angle_deg) {
  JointCommand c;
  c.stamp(wall_now());
  c.names({"hip_pitch", "ankle_pitch"});  // other joints are ignored
  c.position_deg({99.0, angle_deg});
  return c;
}

bool lengths_are(const MuscleCommand& m, double ta, double sol) {
  return m.length_m().size() == 2 && std::abs(m.length_m()[0] - ta) < 1e-12 && std::abs(m.length_m()[1] - sol) < 1e-12;
}

/// Publishes @p command every 50 ms until @p collector has a sample matching @p match.
template <class T>
std::optional<T> command_until(core::Publisher<JointCommand>& pub, double angle_deg, Collector<T>& collector,
                               const std::function<bool(const T&)>& match) {
  std::optional<T> found;
  test::eventually([&] {
    pub.publish(joint_command(angle_deg));
    found = collector.wait_for(match, 50ms);
    return found.has_value();
  });
  return found;
}

TEST(MuscleActuatorAdapterNode, TurnsJointCommandsIntoTableLengthsAndClampsOverRange) {
  const TableFile table(kTable);
  auto node_context = test::loopback_context(kCommandDomain, "adapter");
  auto probe_context = test::loopback_context(kCommandDomain, "probe");
  Collector<MuscleCommand> commands(probe_context, "musashi/muscle_command", core::qos::kCommand.with_depth(1000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  core::Publisher<JointCommand> pub(probe_context, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand);
  auto node = make_adapter(node_context, "mad_command", table.path());
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(commands.wait_matched()) << "muscle_command not discovered within 10 s";
  ASSERT_TRUE(test::eventually([&] { return pub.matched_subscriptions() > 0; }, test::kDiscoveryTimeout));

  // 0°: the table row minus the pretension.
  const auto at_zero = command_until<MuscleCommand>(pub, 0.0, commands, [](const MuscleCommand& m) {
    return lengths_are(m, 0.41 - 0.001, 0.29 - 0.002);
  });
  ASSERT_TRUE(at_zero) << "no muscle_command with the 0° lengths within 5 s";
  EXPECT_EQ(at_zero->names(), (std::vector<std::string>{"ta", "sol"}));
  EXPECT_EQ(at_zero->max_tension_n(), kTensionLimit);

  // -10°: halfway between the first two rows.
  EXPECT_TRUE(command_until<MuscleCommand>(pub, -10.0, commands, [](const MuscleCommand& m) {
    return lengths_are(m, 0.405 - 0.001, 0.295 - 0.002);
  })) << "no muscle_command with the -10° lengths";

  // 70° is beyond the 55° joint limit: clamped, and the diagnostic says so.
  EXPECT_TRUE(command_until<MuscleCommand>(pub, 70.0, commands, [](const MuscleCommand& m) {
    return lengths_are(m, 0.44 - 0.001, 0.25 - 0.002);
  })) << "no muscle_command with the clamped 55° lengths";
  const auto warned = diagnostics.wait_for([](const DiagnosticArray& a) {
    for (const auto& s : a.status()) {
      if (s.name() == "mad_command" && s.level() == diagnostic_msgs::msg::DiagnosticStatus_Constants::WARN &&
          s.message().find("joint command 70.0 deg clamped to 55.0 deg") != std::string::npos) {
        return true;
      }
    }
    return false;
  });
  EXPECT_TRUE(warned) << "no WARN diagnostic about the clamped command";
  EXPECT_TRUE(node->trigger(core::Transition::ActiveShutdown).succeeded());
}

TEST(MuscleActuatorAdapterNode, TurnsMuscleStateIntoJointState) {
  const TableFile table(kTable);
  auto node_context = test::loopback_context(kStateDomain, "adapter");
  auto probe_context = test::loopback_context(kStateDomain, "probe");
  Collector<JointState> states(probe_context, "musashi/joint_state", core::qos::kSensor.with_depth(1000));
  core::Publisher<MuscleState> pub(probe_context, core::dds_topic_name("musashi/muscle_state"), core::qos::kSensor);
  auto node = make_adapter(node_context, "mad_state", table.path());
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(states.wait_matched()) << "joint_state not discovered within 10 s";
  ASSERT_TRUE(test::eventually([&] { return pub.matched_subscriptions() > 0; }, test::kDiscoveryTimeout));

  // Winch lengths of -10° (table minus pretension), in the robot's own muscle order.
  MuscleState m;
  m.names({"sol", "ta"});
  m.length_m({0.295 - 0.002, 0.405 - 0.001});
  m.tension_n({100.0, 120.0});
  m.temperature_c({30.0, 31.0});
  std::optional<JointState> found;
  std::vector<std::int64_t> sent_ns;  // stamps of the -9.0° readings
  test::eventually([&] {
    // Two encoder readings 10 ms apart: 0.5° → 50 deg/s (velocity filter off in this test).
    const std::int64_t t = core::from_time_msg(wall_now());
    m.stamp(core::to_time_msg(t));
    m.joint_encoder_deg(-9.5);
    pub.publish(m);
    m.stamp(core::to_time_msg(t + 10'000'000));
    sent_ns.push_back(t + 10'000'000);
    m.joint_encoder_deg(-9.0);
    pub.publish(m);
    found = states.wait_for([](const JointState& s) { return s.position_deg().size() == 1 && s.position_deg()[0] == -9.0; },
                            50ms);
    return found.has_value();
  });
  ASSERT_TRUE(found) << "no joint_state from muscle_state within 5 s";
  EXPECT_EQ(found->names(), std::vector<std::string>{"ankle_pitch"});
  EXPECT_NEAR(found->velocity_dps()[0], 50.0, 1e-6);
  EXPECT_NEAR(found->position_from_muscles_deg()[0], -10.0, 1e-9);
  EXPECT_NE(std::find(sent_ns.begin(), sent_ns.end(), core::from_time_msg(found->stamp())), sent_ns.end())
      << "joint_state is stamped with its muscle_state's measurement time";
  EXPECT_TRUE(node->trigger(core::Transition::ActiveShutdown).succeeded());
}

TEST(MuscleActuatorAdapterNode, HoldsAMuscleOverItsTensionLimitAndSaysSo) {
  const TableFile table(kTable);
  auto node_context = test::loopback_context(kTensionDomain, "adapter");
  auto probe_context = test::loopback_context(kTensionDomain, "probe");
  Collector<MuscleCommand> commands(probe_context, "musashi/muscle_command", core::qos::kCommand.with_depth(1000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  core::Publisher<JointCommand> command_pub(probe_context, core::dds_topic_name("musashi/joint_command"),
                                            core::qos::kCommand);
  core::Publisher<MuscleState> state_pub(probe_context, core::dds_topic_name("musashi/muscle_state"),
                                         core::qos::kSensor);
  auto node = make_adapter(node_context, "mad_tension", table.path());
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(commands.wait_matched()) << "muscle_command not discovered within 10 s";
  ASSERT_TRUE(test::eventually([&] { return command_pub.matched_subscriptions() > 0 && state_pub.matched_subscriptions() > 0; },
                               test::kDiscoveryTimeout));
  ASSERT_TRUE(command_until<MuscleCommand>(command_pub, 0.0, commands, [](const MuscleCommand& m) {
    return lengths_are(m, 0.41 - 0.001, 0.29 - 0.002);
  })) << "no muscle_command at 0°";

  // sol pulls 700 N (> its 650 N limit): towards 55° ta lengthens, sol must not shorten.
  MuscleState m;
  m.names({"ta", "sol"});
  m.length_m({0.409, 0.288});
  m.tension_n({100.0, 700.0});
  m.temperature_c({30.0, 30.0});
  m.joint_encoder_deg(0.0);
  std::optional<MuscleCommand> held;
  test::eventually([&] {
    m.stamp(wall_now());
    state_pub.publish(m);
    command_pub.publish(joint_command(55.0));
    held = commands.wait_for([](const MuscleCommand& c) { return lengths_are(c, 0.44 - 0.001, 0.29 - 0.002); }, 20ms);
    return held.has_value();
  });
  ASSERT_TRUE(held) << "no muscle_command with ta at 55° and sol held at 0°";
  EXPECT_TRUE(diagnostics.wait_for([](const DiagnosticArray& a) {
    for (const auto& s : a.status()) {
      if (s.name() == "mad_tension" && s.message().find("tension limit: sol at 700.0 N > 650.0 N") != std::string::npos) {
        return true;
      }
    }
    return false;
  })) << "no diagnostic about sol's tension limit";
  EXPECT_TRUE(node->trigger(core::Transition::ActiveShutdown).succeeded());
}

TEST(MuscleActuatorAdapterNode, WalksTheLifecycleAndCommandsOnlyWhileActive) {
  const TableFile table(kTable);
  auto node_context = test::loopback_context(kLifecycleDomain, "adapter");
  auto probe_context = test::loopback_context(kLifecycleDomain, "probe");
  Collector<MuscleCommand> commands(probe_context, "musashi/muscle_command", core::qos::kCommand.with_depth(1000));
  core::Publisher<JointCommand> pub(probe_context, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand);
  auto node = make_adapter(node_context, "mad_lifecycle", table.path());
  EXPECT_EQ(node->state(), core::State::Unconfigured);

  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
    EXPECT_EQ(node->state(), core::State::Inactive);
    ASSERT_TRUE(commands.wait_matched());
    ASSERT_TRUE(test::eventually([&] { return pub.matched_subscriptions() > 0; }, test::kDiscoveryTimeout));
    for (int i = 0; i < 5; ++i) {
      pub.publish(joint_command(0.0));
      std::this_thread::sleep_for(40ms);
    }
    EXPECT_EQ(commands.size(), 0u) << "muscle_command sent while inactive";

    ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
    EXPECT_EQ(node->state(), core::State::Active);
    EXPECT_TRUE(command_until<MuscleCommand>(pub, 0.0, commands, [](const MuscleCommand&) { return true; }))
        << "no muscle_command while active";

    ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
    EXPECT_EQ(node->state(), core::State::Inactive);
    std::this_thread::sleep_for(50ms);  // let samples already on the wire arrive
    commands.clear();
    for (int i = 0; i < 5; ++i) {
      pub.publish(joint_command(0.0));
      std::this_thread::sleep_for(40ms);
    }
    EXPECT_EQ(commands.size(), 0u) << "muscle_command sent after deactivate";
    ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
    EXPECT_EQ(node->state(), core::State::Unconfigured);
  }
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
  EXPECT_EQ(node->state(), core::State::Finalized);
}

TEST(MuscleActuatorAdapterNode, RejectsBadTablesAndParametersAtConfigure) {
  auto context = test::loopback_context(kParameterDomain, "params");
  const TableFile good(kTable);
  auto node = make_adapter(context, "mad_params", good.path());
  const std::vector<core::Parameter> defaults = {
      {"table_file", good.path()}, {"pretension_m", kPretension}, {"joint_max_deg", 55.0}};
  // One bad setting at a time: configure fails naming it and the node stays unconfigured.
  const auto configure_reason = [&](core::Parameter bad) {
    EXPECT_TRUE(node->parameters().set(defaults).successful);
    const core::SetResult set = node->parameters().set({bad});
    EXPECT_TRUE(set.successful) << set.reason;
    const core::TransitionResult r = node->trigger(core::Transition::Configure);
    EXPECT_FALSE(r.succeeded());
    EXPECT_EQ(node->state(), core::State::Unconfigured);
    return r.reason;
  };
  {
    const TableFile bad("muscles: [ta, sol]\nrows:\n  - [0, 0.4, 0.3]\n  - [10, 0.41, 0.29]\n  - [5, 0.42, 0.28]\n");
    const std::string reason = configure_reason({"table_file", bad.path()});
    EXPECT_NE(reason.find(bad.path() + ":5"), std::string::npos) << reason;
    EXPECT_NE(reason.find("increase"), std::string::npos) << reason;
  }
  {
    const TableFile short_table("muscles: [ta, sol]\nrows:\n  - [0, 0.4, 0.3]\n");
    const std::string reason = configure_reason({"table_file", short_table.path()});
    EXPECT_NE(reason.find(short_table.path() + ":2"), std::string::npos) << reason;
    EXPECT_NE(reason.find("at least 2 rows"), std::string::npos) << reason;
  }
  {
    const TableFile malformed("muscles: [ta, sol]\nrows:\n  - [0, 0.4]\n  - [10, 0.41, 0.29]\n");
    EXPECT_NE(configure_reason({"table_file", malformed.path()}).find(malformed.path() + ":3"), std::string::npos);
  }
  EXPECT_NE(configure_reason({"table_file", "/nonexistent/table.yaml"}).find("/nonexistent/table.yaml"),
            std::string::npos);
  EXPECT_EQ(configure_reason({"pretension_m", std::vector<double>{0.001}}),
            "pretension_m has 1 values: " + good.path() + " has 2 muscles");
  EXPECT_EQ(configure_reason({"joint_max_deg", 60.0}),
            "joint range [-20, 60] deg: outside the table's range [-20, 55] deg");

  // With the defaults back, the same node configures.
  ASSERT_TRUE(node->parameters().set(defaults).successful);
  EXPECT_TRUE(node->trigger(core::Transition::Configure).succeeded());
}

TEST(MuscleActuatorAdapterNode, ConfiguresFromTheShippedParameterFileAndTable) {
  const std::string table_path = std::string(DDC_CONFIG_DIR) + "/joint_muscle_table.yaml";
  if (!std::filesystem::exists(table_path)) GTEST_SKIP() << table_path << " not generated yet (ddc_experiment make-table)";
  auto context = test::loopback_context(kShippedFileDomain, "adapter");
  std::vector<core::ParameterOverride> params = core::load_parameter_file(
      std::string(DDC_CONFIG_DIR) + "/muscle_actuator_adapter.yaml", "muscle_actuator_adapter");
  params.push_back(param("table_file", table_path));  // the file's path is relative to the project root
  auto node = core::make_node<MuscleActuatorAdapterNode>(context, core::NodeOptions{"muscle_actuator_adapter", params});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter of the node";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
}

}  // namespace
}  // namespace ddc::muscle
