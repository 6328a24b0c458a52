// dataset_recorder's session.mcap: every recorded topic plus clock, diagnostics and the graph's
// transition events, as raw CDR with their omgidl schemas; the same samples as the CSVs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "ddc/core/runtime/raw.hpp"
#include "ddc/dataset_recorder/files.hpp"
#include "ddc/dataset_recorder/metadata.hpp"
#include "ddc/mcap/reader.hpp"
#include "ddc/types/registry.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/trainer/training_job.hpp"
#include "session_recording.hpp"

namespace {

namespace fs = std::filesystem;
using namespace ddc;

TEST(McapSession, RecorderWritesEveryTopicAsReceivedBesideTheCsvs) {
  test::Scratch root("mcap_it_session");
  const std::string dir = test::record_session(4, root.str(), 2.0);
  ASSERT_FALSE(dir.empty()) << "the recording failed";
  const auto metadata = dataset_recorder::read_metadata(dir + "/metadata.yaml");
  EXPECT_EQ(metadata.mcap_file, "session.mcap");
  EXPECT_TRUE(metadata.csv);
  mcap::Reader reader(dir + "/session.mcap");
  reader.verify();
  const mcap::Summary& s = reader.summary();
  EXPECT_EQ(s.statistics->message_count, metadata.mcap_messages);
  std::map<std::string, const mcap::Channel*> by_topic;
  for (const auto& [id, c] : s.channels) by_topic[c.topic] = &c;
  for (const char* topic : {"vehicle/state", "musashi/joint_state", "musashi/joint_command", "controller/status",
                            "controller/target", "clock", "diagnostics", "other_node/transition_event"}) {
    ASSERT_EQ(by_topic.count(topic), 1u) << topic << " is not in session.mcap";
    const mcap::Channel& c = *by_topic[topic];
    EXPECT_EQ(c.message_encoding, "cdr");
    const mcap::Schema& schema = s.schemas.at(c.schema_id);
    EXPECT_EQ(schema.encoding, "omgidl");
    const types::TypeInfo* info = types::find_type(schema.name);
    ASSERT_NE(info, nullptr) << schema.name;
    EXPECT_EQ(std::string(schema.data.begin(), schema.data.end()), info->omgidl_schema);
    EXPECT_EQ(c.metadata.at("dds_type"), info->dds_name);
  }
  ASSERT_TRUE(s.metadata.size() == 1 && s.metadata[0].name == "ddc_session");

  // vehicle/state: the CSV rows are the MCAP messages, decoded, one for one.
  const dataset_recorder::CsvTable csv = dataset_recorder::read_csv(dir + "/vehicle_state.csv");
  std::vector<ddc_msgs::msg::VehicleState> decoded;
  std::vector<std::uint64_t> log_times;
  ddc_msgs::msg::VehicleStatePubSubType type;
  std::map<std::string, std::size_t> counts;
  std::vector<std::string> transitions;
  reader.read_messages([&](const mcap::Channel& c, const mcap::Message& m) {
    ++counts[c.topic];
    EXPECT_EQ(core::check_encapsulation(m.data), "") << c.topic;
    if (c.topic == "vehicle/state") {
      ddc_msgs::msg::VehicleState v;
      ASSERT_TRUE(core::deserialize_raw(type, m.data, &v));
      decoded.push_back(v);
      log_times.push_back(m.log_time);
    }
    if (c.topic == "other_node/transition_event") {
      ddc_msgs::msg::TransitionEventPubSubType t;
      ddc_msgs::msg::TransitionEvent e;
      ASSERT_TRUE(core::deserialize_raw(t, m.data, &e));
      transitions.push_back(e.transition().label());
    }
  });
  ASSERT_GT(decoded.size(), 50u);  // 50 Hz for 2 s
  ASSERT_EQ(csv.rows.size(), decoded.size());
  for (std::size_t i = 0; i < decoded.size(); ++i) {
    EXPECT_EQ(csv.rows[i][0], std::to_string(log_times[i])) << "row " << i << ": receive time = log_time";
    EXPECT_EQ(std::stod(csv.rows[i][2]), decoded[i].speed_kmh()) << "row " << i;
  }
  EXPECT_EQ(counts["musashi/joint_command"], dataset_recorder::read_csv(dir + "/joint_command.csv").rows.size());
  EXPECT_GT(counts["clock"], 50u);
  EXPECT_LE(counts["clock"], 210u);  // 100 Hz published, at most one per 10 ms kept
  EXPECT_GT(counts["diagnostics"], 0u);
  // Two events per transition, as ROS 2's lifecycle: the transition, then its result.
  const std::vector<std::string> expected = {"configure",  "transition_success", "activate",
                                             "transition_success", "deactivate", "transition_success"};
  EXPECT_EQ(transitions, expected);

  // The trainer reads the MCAP session: the stream rebuilt from session.mcap is stream.csv's.
  const auto csv_rows = ddcnet::read_stream_csv(dir + "/stream.csv");
  ASSERT_GT(csv_rows.size(), 3u);
  const fs::path mcap_only = fs::path(root.str()) / "mcap_only";
  fs::create_directories(mcap_only);
  fs::copy_file(dir + "/session.mcap", mcap_only / "session.mcap");
  EXPECT_EQ(trainer::resolve_dataset_path(mcap_only.string()), (mcap_only / "session.mcap").string());
  const trainer::Dataset from_mcap = trainer::read_growing_stream(mcap_only.string());
  ASSERT_EQ(from_mcap.rows.size(), csv_rows.size());
  for (std::size_t i = 0; i < csv_rows.size(); ++i) {
    EXPECT_NEAR(from_mcap.rows[i].time_s, csv_rows[i].time_s, 1e-9) << i;
    EXPECT_EQ(from_mcap.rows[i].velocity_kmh, csv_rows[i].velocity_kmh) << i;
    EXPECT_EQ(from_mcap.rows[i].command_deg, csv_rows[i].command_deg) << i;
    EXPECT_EQ(from_mcap.rows[i].joint_angle_deg, csv_rows[i].joint_angle_deg) << i;
    EXPECT_EQ(from_mcap.rows[i].target_kmh, csv_rows[i].target_kmh) << i;
  }
  EXPECT_NE(from_mcap.id.find("session.mcap:fnv1a64:"), std::string::npos) << from_mcap.id;
}

TEST(McapSession, CsvFalseWritesOnlyTheMcapAndMetadata) {
  test::Scratch root("mcap_it_nocsv");
  auto context = test::loopback_context(5, "recorder");
  auto node = core::make_node<dataset_recorder::DatasetRecorderNode>(
      context, core::NodeOptions{"dataset_recorder", {test::param("root_dir", root.str()), test::param("csv", false)}});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  // Cleanup removes the recording participant before the next node's participant comes and goes
  // in this process: Fast DDS 2.9.1 can use a removed participant's builtin reader when a
  // participant of the same process deletes an endpoint soon after (eProsima/Fast-DDS#5034).
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  std::vector<std::string> files;
  for (const auto& session : fs::directory_iterator(root.str())) {
    if (!session.is_directory()) continue;  // the `.recording` marker
    for (const auto& f : fs::directory_iterator(session.path())) files.push_back(f.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"metadata.yaml", "session.mcap"}));

  auto both_off = core::make_node<dataset_recorder::DatasetRecorderNode>(
      test::loopback_context(5, "off"), core::NodeOptions{"recorder_off",
                                                          {test::param("root_dir", root.str()), test::param("csv", false),
                                                           test::param("mcap", false)}});
  const auto r = both_off->trigger(core::Transition::Configure);
  EXPECT_FALSE(r.succeeded());
}


/// The topics of every reader that discovery reports (DDS thread).
class ReaderTopics : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    std::lock_guard lock(mutex_);
    if (info.status == Info::DISCOVERED_READER) topics_.insert(info.info.topicName().to_string());
    if (info.status == Info::REMOVED_READER) removed_readers_.insert(info.info.topicName().to_string());
  }
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    if (info.status != Info::REMOVED_PARTICIPANT && info.status != Info::DROPPED_PARTICIPANT) return;
    std::lock_guard lock(mutex_);
    removed_participants_.insert(info.info.m_participantName.to_string());
  }
  bool has(const std::string& dds_topic) const {
    std::lock_guard lock(mutex_);
    return topics_.count(dds_topic) != 0;
  }
  bool reader_removed(const std::string& dds_topic) const {
    std::lock_guard lock(mutex_);
    return removed_readers_.count(dds_topic) != 0;
  }
  bool participant_removed(const std::string& name) const {
    std::lock_guard lock(mutex_);
    return removed_participants_.count(name) != 0;
  }

 private:
  mutable std::mutex mutex_;
  std::set<std::string> topics_;
  std::set<std::string> removed_readers_;
  std::set<std::string> removed_participants_;
};

/// The stamps [ns] of the joint_command rows of @p session_dir (column 1, sample_time_ns).
std::vector<std::int64_t> command_stamps(const std::string& session_dir) {
  std::vector<std::int64_t> out;
  const fs::path csv = fs::path(session_dir) / "joint_command.csv";
  if (!fs::exists(csv)) return out;
  for (const auto& row : dataset_recorder::read_csv(csv.string()).rows) out.push_back(std::stoll(row[1]));
  return out;
}

TEST(McapSession, ReadersLiveFromConfigureSoEachActivateRecordsFromItsFirstSample) {
  // The recording participant and its readers are made at configure: a writer matches them while
  // the recorder is inactive, nothing it sends then is recorded, and what it sends right after an
  // activate is (no discovery after the activate). A `<node>/transition_event` found while
  // inactive is recorded from the activate on. Cleanup removes the readers. Domain 55.
  constexpr int kDomain = 55;
  using namespace std::chrono_literals;
  test::Scratch root("mcap_it_readers");
  auto node = core::make_node<dataset_recorder::DatasetRecorderNode>(
      test::loopback_context(kDomain, "recorder"),
      core::NodeOptions{"dataset_recorder", {test::param("root_dir", root.str()), test::param("session_prefix", "r_")}});
  ReaderTopics readers;
  core::ContextOptions o;
  o.domain_id = kDomain;
  o.name = "feed";
  o.transport = core::Transport::UdpLoopback;
  o.discovery_listener = &readers;
  auto feed = core::Context::create(o);
  core::Publisher<ddc_msgs::msg::JointCommand> command(feed, core::dds_topic_name("musashi/joint_command"),
                                                       core::qos::kCommand);
  // A second reader of the commands: once it has a sample, the recorder's reader (same writer,
  // same loopback) has had it offered too.
  test::Collector<ddc_msgs::msg::JointCommand> seen(test::loopback_context(kDomain, "seen"), "musashi/joint_command",
                                                    core::qos::kCommand);
  const auto send = [&](std::int64_t stamp_ns) {
    ddc_msgs::msg::JointCommand c;
    c.stamp(core::to_time_msg(stamp_ns));
    c.names({"ankle_pitch"});
    c.position_deg({20.0});
    command.publish(c);
    std::this_thread::sleep_for(20ms);  // within the writer's history depth (10) even unacknowledged
  };
  const auto received = [&](std::int64_t stamp_ns) {
    return seen.wait_for([&](const ddc_msgs::msg::JointCommand& c) { return core::from_time_msg(c.stamp()) == stamp_ns; })
        .has_value();
  };

  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(test::eventually([&] { return command.matched_subscriptions() >= 2; }, test::kDiscoveryTimeout))
      << "configured, the recorder has no joint_command reader";
  auto other = core::make_node<core::Node>(test::loopback_context(kDomain, "early"), core::NodeOptions{"early_node", {}});
  ASSERT_TRUE(test::eventually([&] { return readers.has(core::dds_topic_name("early_node/transition_event")); },
                               test::kDiscoveryTimeout))
      << "the inactive recorder does not read early_node/transition_event";
  other->trigger(core::Transition::Configure);  // while the recorder is inactive: not recorded
  for (std::int64_t k = 1; k <= 5; ++k) send(k);
  ASSERT_TRUE(received(5));
  std::this_thread::sleep_for(200ms);

  // Each activate records from its first sample: sent at once, all of them are there.
  std::vector<std::string> sessions;
  for (std::int64_t cycle = 1; cycle <= 2; ++cycle) {
    SCOPED_TRACE("activate " + std::to_string(cycle));
    ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
    std::string dir;
    for (const auto& e : fs::directory_iterator(root.str())) {
      if (e.is_directory() && std::find(sessions.begin(), sessions.end(), e.path().string()) == sessions.end()) {
        dir = e.path().string();
      }
    }
    ASSERT_FALSE(dir.empty()) << "no new session";
    sessions.push_back(dir);
    if (cycle == 1) other->trigger(core::Transition::Activate);
    std::vector<std::int64_t> expected;
    for (std::int64_t k = 1; k <= 5; ++k) {
      expected.push_back(100 * cycle + k);
      send(100 * cycle + k);
    }
    ASSERT_TRUE(received(100 * cycle + 5));
    EXPECT_TRUE(test::eventually([&] { return command_stamps(dir).size() >= expected.size(); }, test::kDiscoveryTimeout));
    ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
    EXPECT_EQ(command_stamps(dir), expected) << "not every command sent right after the activate, or one sent "
                                                "while inactive";
    // Inactive again: what is sent now is not recorded (in the next session either).
    for (std::int64_t k = 1; k <= 3; ++k) send(100 * cycle + 50 + k);
    ASSERT_TRUE(received(100 * cycle + 53));
    std::this_thread::sleep_for(200ms);
  }

  // early_node's transitions while the recorder was active: activate and its result only.
  std::vector<std::string> transitions;
  mcap::Reader reader(sessions[0] + "/session.mcap");
  reader.read_messages([&](const mcap::Channel& c, const mcap::Message& m) {
    if (c.topic != "early_node/transition_event") return;
    ddc_msgs::msg::TransitionEventPubSubType t;
    ddc_msgs::msg::TransitionEvent e;
    ASSERT_TRUE(core::deserialize_raw(t, m.data, &e));
    transitions.push_back(e.transition().label());
  });
  EXPECT_EQ(transitions, (std::vector<std::string>{"activate", "transition_success"}));

  // Cleanup: the recording participant goes with its readers.
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  // Asked of discovery, not of the feed's writer: Fast DDS 2.9.1 does not always unmatch a writer
  // from a reader of a deleted participant of the same process (the writer's own
  // publication-matched status stays at 2 in about half the runs, while its participant has
  // seen the reader and then the participant removed; later releases unmatch same-process
  // participants on deletion, eProsima/Fast-DDS#4817).
  EXPECT_TRUE(test::eventually([&] { return readers.reader_removed(core::dds_topic_name("musashi/joint_command")); },
                               test::kDiscoveryTimeout))
      << "the recorder's joint_command reader outlived cleanup";
  EXPECT_TRUE(test::eventually([&] { return readers.participant_removed("recorder_recording"); }, test::kDiscoveryTimeout))
      << "the recorder's recording participant outlived cleanup";
}

}  // namespace
