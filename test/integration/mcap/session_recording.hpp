#pragma once
// A short real recording for the MCAP tests: the dataset_recorder node in-process, fed over
// loopback DDS by publishers of the recorded topics (vehicle/state at 50 Hz, joint_state at
// 100 Hz, joint_command and controller/status at 5 Hz, one controller/target), a 100 Hz clock
// and a second lifecycle node that goes through configure/activate (its diagnostics and
// transition events). Wall time (no use_sim_time), so the recorded spacing is real spacing.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>

#include "adapter_test_util.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/dataset_recorder/dataset_recorder_node.hpp"

namespace ddc::test {

/// Records about @p seconds into a session under @p root (created); returns its directory.
inline std::string record_session(int domain, const std::string& root, double seconds) {
  using namespace std::chrono_literals;
  namespace fs = std::filesystem;
  auto node_context = loopback_context(domain, "recorder");
  auto feed_context = loopback_context(domain, "feed");
  auto node = core::make_node<dataset_recorder::DatasetRecorderNode>(
      node_context, core::NodeOptions{"dataset_recorder",
                                      {param("root_dir", root), param("session_prefix", "mcap_"),
                                       param("metadata_period_s", 0.5), param("mcap_chunk_duration_s", 0.5)}});
  if (!node->trigger(core::Transition::Configure).succeeded()) return "";
  if (!node->trigger(core::Transition::Activate).succeeded()) return "";
  const std::string session = node->parameters().get_as<std::string>("root_dir");
  std::string dir;
  // The session directory (not the recorder's `.recording` marker beside it).
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory()) dir = e.path().string();
  }

  core::Publisher<ddc_msgs::msg::VehicleState> vehicle(feed_context, core::dds_topic_name("vehicle/state"), core::qos::kSensor);
  core::Publisher<ddc_msgs::msg::JointState> joint(feed_context, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor);
  core::Publisher<ddc_msgs::msg::JointCommand> command(feed_context, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand);
  core::Publisher<ddc_msgs::msg::ControllerStatus> status(feed_context, core::dds_topic_name("controller/status"), core::qos::kSensor);
  core::Publisher<ddc_msgs::msg::ControllerTarget> target(feed_context, core::dds_topic_name("controller/target"), core::qos::kCommand);
  core::Publisher<rosgraph_msgs::msg::Clock> clock(feed_context, core::dds_topic_name("clock"), core::qos::kClock);
  const bool matched = eventually(
      [&] {
        return vehicle.matched_subscriptions() > 0 && joint.matched_subscriptions() > 0 &&
               command.matched_subscriptions() > 0 && status.matched_subscriptions() > 0 &&
               target.matched_subscriptions() > 0 && clock.matched_subscriptions() > 0;
      },
      kDiscoveryTimeout);
  if (!matched) return "";
  // Another node on the graph: its transition events and diagnostics are recorded too.
  auto other = core::make_node<core::Node>(loopback_context(domain, "other"), core::NodeOptions{"other_node", {}});
  std::this_thread::sleep_for(1500ms);  // the recorder discovers other_node/transition_event
  other->trigger(core::Transition::Configure);
  other->trigger(core::Transition::Activate);

  ddc_msgs::msg::ControllerTarget t;
  t.stamp(core::to_time_msg(0));
  t.profile(0);
  t.values({12.5});
  target.publish(t);
  const auto start = std::chrono::steady_clock::now();
  const int ticks = static_cast<int>(seconds * 100);
  for (int k = 0; k < ticks; ++k) {
    std::this_thread::sleep_until(start + k * 10ms);
    const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch()).count();
    rosgraph_msgs::msg::Clock c;
    c.clock(core::to_time_msg(now));
    clock.publish(c);
    ddc_msgs::msg::JointState j;
    j.stamp(core::to_time_msg(now));
    j.names({"ankle_pitch"});
    j.position_deg({10.0 + 0.01 * k});
    j.velocity_dps({1.0});
    j.position_from_muscles_deg({10.0 + 0.01 * k});
    joint.publish(j);
    if (k % 2 == 0) {
      ddc_msgs::msg::VehicleState v;
      v.stamp(core::to_time_msg(now));
      v.speed_kmh(12.5 + 3.0 * std::sin(0.02 * k) + 1e-7 * k);  // distinct per sample
      v.accel_mps2(0.1);
      v.accel_pedal(0.2);
      v.motor_torque_nm(40.0);
      v.valid(true);
      v.age_ms(5);
      vehicle.publish(v);
    }
    if (k % 20 == 0) {
      ddc_msgs::msg::JointCommand m;
      m.stamp(core::to_time_msg(now));
      m.names({"ankle_pitch"});
      m.position_deg({15.0 + 0.1 * k});
      command.publish(m);
      ddc_msgs::msg::ControllerStatus st;
      st.stamp(core::to_time_msg(now));
      st.mode("ddc");
      st.target_kmh(12.5);
      st.speed_kmh(12.0);
      st.command_deg(15.0);
      st.predicted_kmh(std::vector<double>(10, 12.4));
      status.publish(st);
    }
  }
  std::this_thread::sleep_for(500ms);  // the last samples arrive
  other->trigger(core::Transition::Deactivate);
  std::this_thread::sleep_for(500ms);
  if (!node->trigger(core::Transition::Deactivate).succeeded()) return "";
  // The recording participant goes before the other participants of this process (see
  // McapSession.CsvFalseWritesOnlyTheMcapAndMetadata: eProsima/Fast-DDS#5034 in 2.9.1).
  if (!node->trigger(core::Transition::Cleanup).succeeded()) return "";
  (void)session;
  return dir;
}

}  // namespace ddc::test
