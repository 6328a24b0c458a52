// dataset_recorder over loopback: synthetic topics in, a session directory out; the record
// service; lifecycle; an unwritable root_dir; SIGKILL of the executable mid-session.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/control/coverage.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/dataset_recorder/dataset_recorder_node.hpp"
#include "ddc/dataset_recorder/files.hpp"
#include "ddc/dataset_recorder/metadata.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/trainer/training_job.hpp"
#include "process.hpp"

namespace ddc::dataset_recorder {
namespace {

using namespace std::chrono_literals;
using test::eventually;
namespace fs = std::filesystem;
using RecordRequest = ddc_srvs::srv::Record_Request;
using RecordResponse = ddc_srvs::srv::Record_Response;

// Domains 90–93 are this file's.
constexpr int kSessionDomain = 90;
constexpr int kUnwritableDomain = 91;
constexpr int kKillDomain = 92;
constexpr int kShippedFileDomain = 93;

constexpr std::int64_t kSimStartNs = 1000'000'000'000;  // 1000 s of sim time
constexpr std::int64_t kPeriodNs = 200'000'000;
constexpr int kTicks = 20;
constexpr int kInvalidFrom = 5, kInvalidTo = 7;  // ticks with vehicle/state valid = false
constexpr int kCoverageHorizon = 5;              // the session test's coverage.horizon [ticks]

using ddc::test::Scratch;

using ddc::test::param;

/// Data lines of a CSV being written (complete lines minus the header).
std::size_t data_lines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines > 0 ? lines - 1 : 0;
}

std::vector<std::string> session_dirs(const std::string& root) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    if (e.is_directory()) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The test's side of the topics.
struct Feeder {
  explicit Feeder(std::shared_ptr<core::Context> c)
      : vehicle(c, core::dds_topic_name("vehicle/state"), core::qos::kSensor),
        joint(c, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor),
        command(c, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand),
        status(c, core::dds_topic_name("controller/status"), core::qos::kSensor),
        target(c, core::dds_topic_name("controller/target"), core::qos::kCommand) {}
  bool matched() const {
    return vehicle.matched_subscriptions() > 0 && joint.matched_subscriptions() > 0 &&
           command.matched_subscriptions() > 0 && status.matched_subscriptions() > 0 &&
           target.matched_subscriptions() > 0;
  }
  ddc_msgs::msg::VehicleState vehicle_msg(std::int64_t t, int k, bool valid) const {
    ddc_msgs::msg::VehicleState m;
    m.stamp(core::to_time_msg(t));
    m.speed_kmh(0.5 * k);
    m.valid(valid);
    return m;
  }
  ddc_msgs::msg::JointState joint_msg(std::int64_t t, int k) const {
    ddc_msgs::msg::JointState m;
    m.stamp(core::to_time_msg(t));
    m.names({"ankle_pitch"});
    m.position_deg({10.0 + k});
    m.velocity_dps({0.0});
    m.position_from_muscles_deg({10.0 + k});
    return m;
  }
  ddc_msgs::msg::ControllerStatus status_msg(std::int64_t t) const {
    ddc_msgs::msg::ControllerStatus m;
    m.stamp(core::to_time_msg(t));
    m.mode("random");
    m.target_kmh(5.0);
    return m;
  }
  ddc_msgs::msg::JointCommand command_msg(std::int64_t t, int k) const {
    ddc_msgs::msg::JointCommand m;
    m.stamp(core::to_time_msg(t));
    m.names({"ankle_pitch"});
    m.position_deg({20.0 + k});
    return m;
  }
  core::Publisher<ddc_msgs::msg::VehicleState> vehicle;
  core::Publisher<ddc_msgs::msg::JointState> joint;
  core::Publisher<ddc_msgs::msg::JointCommand> command;
  core::Publisher<ddc_msgs::msg::ControllerStatus> status;
  core::Publisher<ddc_msgs::msg::ControllerTarget> target;
};

/// Publishes @p message and waits until @p file has @p lines data lines. A best-effort sample
/// (@p resend) is sent again only after kResendAfter without it: lost, not merely late.
constexpr auto kResendAfter = 2s;
template <class Pub, class Msg>
bool deliver(Pub& pub, const Msg& message, const std::string& file, std::size_t lines, bool resend) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    pub.publish(message);
    if (eventually([&] { return data_lines(file) >= lines; }, resend ? kResendAfter : test::kSampleTimeout)) return true;
    if (!resend) return false;
  }
  return false;
}

TEST(DatasetRecorderNode, RecordsTheTopicsIntoASessionAndServesRecord) {
  Scratch root("recorder_it_session");
  auto node_context = test::loopback_context(kSessionDomain, "recorder");
  auto probe_context = test::loopback_context(kSessionDomain, "probe");
  auto node = core::make_node<DatasetRecorderNode>(
      node_context, core::NodeOptions{"dataset_recorder",
                                      {param("root_dir", root.str()), param("use_sim_time", true),
                                       param("session_prefix", "it_"), param("metadata_period_s", 0.5),
                                       param("coverage.horizon", std::int64_t{kCoverageHorizon})}});
  test::Collector<ddc_msgs::msg::RecorderStatus> statuses(probe_context, "recorder/status",
                                                          core::qos::kEvent.with_depth(1000));
  core::Publisher<rosgraph_msgs::msg::Clock> clock(probe_context, "rt/clock", core::qos::kClock);
  ASSERT_TRUE(eventually([&] { return clock.matched_subscriptions() > 0; }, test::kDiscoveryTimeout));
  const auto advance_to = [&](std::int64_t ns) {
    rosgraph_msgs::msg::Clock c;
    c.clock(core::to_time_msg(ns));
    return eventually([&] {
      clock.publish(c);
      return node->now_ns() == ns;
    });
  };
  ASSERT_TRUE(advance_to(kSimStartNs));

  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  EXPECT_TRUE(session_dirs(root.str()).empty()) << "a session before activate";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  const std::vector<std::string> started = session_dirs(root.str());
  ASSERT_EQ(started.size(), 1u) << "auto_start made no session";
  const std::string session = started.front();
  // Named after the wall time (it_YYYYMMDDTHHMMSSZ), not the node's sim time near 1970.
  EXPECT_TRUE(fs::path(session).filename().string().starts_with("it_20")) << session;

  Feeder feed(probe_context);
  ASSERT_TRUE(eventually([&] { return feed.matched(); }, test::kDiscoveryTimeout)) << "recorder topics not matched";
  for (int k = 0; k < kTicks; ++k) {
    const std::int64_t t = kSimStartNs + (k + 1) * kPeriodNs;
    ASSERT_TRUE(advance_to(t));
    const auto n = static_cast<std::size_t>(k + 1);
    const bool valid = !(k >= kInvalidFrom && k < kInvalidTo);
    ASSERT_TRUE(deliver(feed.vehicle, feed.vehicle_msg(t - 1000, k, valid), session + "/vehicle_state.csv", n, true));
    ASSERT_TRUE(deliver(feed.joint, feed.joint_msg(t - 1000, k), session + "/joint_state.csv", n, true));
    ASSERT_TRUE(deliver(feed.status, feed.status_msg(t - 500), session + "/controller_status.csv", n, true));
    ASSERT_TRUE(deliver(feed.command, feed.command_msg(t, k), session + "/joint_command.csv", n, false))
        << "tick " << k;
  }

  // recorder/status every status_period_s (1 s) of sim time, with the session's counts.
  const auto status = statuses.wait_for([&](const ddc_msgs::msg::RecorderStatus& st) {
    return st.session_dir() == session && st.samples() > 0 && st.bytes() > 0 &&
           core::from_time_msg(st.stamp()) > kSimStartNs;
  });
  ASSERT_TRUE(status) << "no recorder/status of the session with samples";
  EXPECT_EQ(status->errors(), 0u);

  core::Client<RecordRequest, RecordResponse> record(probe_context, "dataset_recorder/record");
  RecordRequest request;
  request.command("split");
  const RecordResponse split = record.call(request, 10s);
  ASSERT_TRUE(split.success()) << split.reason();
  const std::vector<std::string> after_split = session_dirs(root.str());
  ASSERT_EQ(after_split.size(), 2u) << "split makes a new session, never overwrites";
  const std::string second_session = after_split.front() == session ? after_split.back() : after_split.front();
  EXPECT_EQ(split.session_dir(), second_session);
  EXPECT_NE(second_session, session);
  request.command("start");
  EXPECT_FALSE(record.call(request, 10s).success()) << "start while recording";
  request.command("rewind");
  const RecordResponse bad = record.call(request, 10s);
  EXPECT_FALSE(bad.success());
  EXPECT_NE(bad.reason().find("rewind"), std::string::npos) << bad.reason();
  request.command("stop");
  const RecordResponse stopped = record.call(request, 10s);
  EXPECT_TRUE(stopped.success()) << stopped.reason();
  EXPECT_EQ(stopped.session_dir(), "");

  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  request.command("start");
  const RecordResponse inactive = record.call(request, 10s);
  EXPECT_FALSE(inactive.success()) << "started a session while inactive";
  EXPECT_NE(inactive.reason().find("not active"), std::string::npos) << inactive.reason();
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
  EXPECT_EQ(node->state(), core::State::Finalized);

  EXPECT_EQ(read_csv(session + "/vehicle_state.csv").rows.size(), static_cast<std::size_t>(kTicks));
  EXPECT_EQ(read_csv(session + "/joint_state.csv").rows.size(), static_cast<std::size_t>(kTicks));
  EXPECT_EQ(read_csv(session + "/controller_status.csv").rows.size(), static_cast<std::size_t>(kTicks));
  EXPECT_EQ(read_csv(session + "/controller_target.csv").rows.size(), 0u);
  const CsvTable commands = read_csv(session + "/joint_command.csv");
  ASSERT_EQ(commands.rows.size(), static_cast<std::size_t>(kTicks));
  EXPECT_EQ(commands.rows[0][0], std::to_string(kSimStartNs + kPeriodNs)) << "receive time = node (sim) time";

  const std::vector<ddcnet::StreamRow> stream = ddcnet::read_stream_csv(session + "/stream.csv");
  ASSERT_EQ(stream.size(), static_cast<std::size_t>(kTicks - (kInvalidTo - kInvalidFrom)));
  for (std::size_t i = 0; i < stream.size(); ++i) {
    const int k = static_cast<int>(i) + (static_cast<int>(i) >= kInvalidFrom ? kInvalidTo - kInvalidFrom : 0);
    EXPECT_NEAR(stream[i].time_s, 0.2 * (k + 1), 1e-9) << "row " << i;
    EXPECT_EQ(stream[i].velocity_kmh, 0.5 * k) << "row " << i;
    EXPECT_EQ(stream[i].joint_angle_deg, 10.0 + k) << "row " << i;
    EXPECT_EQ(stream[i].command_deg, 20.0 + k) << "row " << i;
    EXPECT_EQ(stream[i].target_kmh, 5.0) << "row " << i;
    const bool first = i == 0 || static_cast<int>(i) == kInvalidFrom;
    EXPECT_NEAR(stream[i].acceleration_mps2, first ? 0.0 : 0.5 / 0.2 / 3.6, 1e-12) << "row " << i;
    EXPECT_NEAR(stream[i].joint_velocity_dps, first ? 0.0 : 1.0 / 0.2, 1e-12) << "row " << i;
  }
  const SessionMetadata m = read_metadata(session + "/metadata.yaml");
  EXPECT_EQ(m.state, "stopped");
  EXPECT_EQ(m.source, "plant_sim");
  EXPECT_EQ(m.start_time_ns, kSimStartNs);
  EXPECT_EQ(m.stream_rows, stream.size());
  EXPECT_EQ(m.topics[2].count, static_cast<std::uint64_t>(kTicks));
  // The coverage of the stopped session: its stream rows, binned as control::coverage bins
  // stream.csv's columns, windows by the node's coverage.horizon.
  const control::Coverage& c = m.coverage.value;
  EXPECT_EQ(c.rows, static_cast<long>(m.stream_rows));
  EXPECT_EQ(c.windows, static_cast<long>(m.stream_rows) - kCoverageHorizon);
  std::vector<double> speeds, commands_deg;
  for (const ddcnet::StreamRow& row : stream) {
    speeds.push_back(row.velocity_kmh);
    commands_deg.push_back(row.command_deg);
  }
  control::CoverageParams bins;
  bins.horizon = kCoverageHorizon;
  const control::Coverage expected = control::coverage(speeds, commands_deg, bins);
  EXPECT_EQ(c.speed_kmh, expected.speed_kmh);
  EXPECT_EQ(c.command_deg, expected.command_deg);
  EXPECT_EQ(c.window_speed_kmh, expected.window_speed_kmh);
  EXPECT_EQ(c.speed_kmh.total(), c.rows);
  // Speeds 0.5 k km/h for k = 0..19 without 5 and 6: [0, 0.5) 1, [0.5, 2) 3, [2, 4) 2 rows.
  ASSERT_GE(c.speed_kmh.counts.size(), 3u);
  EXPECT_EQ(c.speed_kmh.counts[0], 1);
  EXPECT_EQ(c.speed_kmh.counts[1], 3);
  EXPECT_EQ(c.speed_kmh.counts[2], 2);
  const SessionMetadata second = read_metadata(second_session + "/metadata.yaml");
  EXPECT_EQ(second.state, "stopped");
  EXPECT_EQ(second.stream_rows, 0u);
  EXPECT_EQ(second.coverage.value.rows, 0);
  EXPECT_EQ(second.coverage.value.speed_kmh.total(), 0);
}

TEST(DatasetRecorderNode, AnUnwritableRootDirFailsConfigureNamingThePath) {
  Scratch scratch("recorder_it_unwritable");
  { std::ofstream(scratch / "a_file") << "x"; }
  const std::string root = scratch / "a_file/datasets";
  auto context = test::loopback_context(kUnwritableDomain, "recorder");
  auto node = core::make_node<DatasetRecorderNode>(context,
                                                   core::NodeOptions{"dataset_recorder", {param("root_dir", root)}});
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(r.succeeded());
  EXPECT_NE(r.reason.find(root), std::string::npos) << r.reason;
  EXPECT_EQ(node->state(), core::State::Unconfigured);
  // Fixed, it configures.
  ASSERT_TRUE(node->parameters().set({{"root_dir", scratch / "datasets"}}).successful);
  EXPECT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->parameters().set({{"source", std::string("simulator")}}).successful);
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  const core::TransitionResult bad_source = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(bad_source.succeeded());
  EXPECT_NE(bad_source.reason.find("source = 'simulator'"), std::string::npos) << bad_source.reason;
}

TEST(DatasetRecorderNode, ConfiguresFromTheShippedParameterFile) {
  Scratch scratch("recorder_it_shipped");
  auto context = test::loopback_context(kShippedFileDomain, "recorder");
  std::vector<core::ParameterOverride> params =
      core::load_parameter_file(std::string(DDC_CONFIG_DIR) + "/dataset_recorder.yaml", "dataset_recorder");
  // Its paths are relative to the project root; the test runs elsewhere.
  params.push_back(param("root_dir", scratch / "datasets"));
  params.push_back(param("controller_params_file", std::string(DDC_CONFIG_DIR) + "/controller.yaml"));
  auto node = core::make_node<DatasetRecorderNode>(context, core::NodeOptions{"dataset_recorder", params});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
}

TEST(DatasetRecorderExecutable, SigkillMidSessionLeavesEveryFileReadable) {
  Scratch root("recorder_it_kill");
  ddc::test::use_loopback_domain(kKillDomain);
  ddc::test::ChildProcess recorder(DDC_RECORDER_PATH, {"--param", "root_dir:=" + root.str(), "--activate"});
  auto context = test::loopback_context(kKillDomain, "feeder");
  Feeder feed(context);
  ASSERT_TRUE(eventually([&] { return feed.matched(); }, 30s)) << "the recorder's topics were not matched within 30 s\n"
                                                               << recorder.output();
  ASSERT_TRUE(eventually([&] { return session_dirs(root.str()).size() == 1; }, 10s)) << "no session directory";
  const std::string session = session_dirs(root.str())[0];
  const std::string stream_path = session + "/stream.csv";
  constexpr std::size_t kRowsBeforeKill = 60;  // enough for a training window (horizon 30)
  bool killed = false;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  for (int k = 0; !killed && std::chrono::steady_clock::now() < deadline; ++k) {
    const std::int64_t t = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
    feed.vehicle.publish(feed.vehicle_msg(t, k % 50, true));
    feed.joint.publish(feed.joint_msg(t, k % 50));
    feed.status.publish(feed.status_msg(t));
    feed.command.publish(feed.command_msg(t, k % 30));
    std::this_thread::sleep_for(5ms);
    if (data_lines(stream_path) >= kRowsBeforeKill) {
      recorder.signal(SIGKILL);  // while the samples keep coming
      killed = true;
    }
  }
  ASSERT_TRUE(killed) << "stream.csv never reached " << kRowsBeforeKill << " rows\n" << recorder.output();
  const ddc::test::Finished f = recorder.wait(10s);
  EXPECT_FALSE(f.timed_out);

  for (const TopicInfo& topic : kTopics) {
    const std::string file = session + "/" + std::string(topic.file);
    EXPECT_NO_THROW(read_csv(file)) << file;
  }
  EXPECT_GT(read_csv(session + "/joint_command.csv").rows.size(), kRowsBeforeKill - 1);
  EXPECT_NO_THROW(read_metadata(session + "/metadata.yaml")) << "metadata.yaml is not whole";
  // The stream: whole, or whole but one torn last line, which the trainer drops.
  const ddcnet::NetworkShape shape;
  const ddc::trainer::Dataset d = ddc::trainer::load_dataset(session, shape, ddcnet::TrainOptions{});
  EXPECT_GE(d.rows.size(), kRowsBeforeKill);
  std::cout << "after SIGKILL: stream.csv " << d.rows.size() << " rows, torn last line: " << std::boolalpha
            << d.dropped_torn_line << "\n";
  if (!d.dropped_torn_line) {
    EXPECT_NO_THROW(ddcnet::read_stream_csv(stream_path));
  }
}

}  // namespace
}  // namespace ddc::dataset_recorder
