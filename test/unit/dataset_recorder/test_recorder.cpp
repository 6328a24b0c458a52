// Recorder: session directories, per-topic CSVs, stream.csv and metadata; write errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "ddc/control/coverage.hpp"

#include "ddc/dataset_recorder/recorder.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "recorder_test_util.hpp"

namespace ddc::dataset_recorder {
namespace {

using test::ScratchDir;

constexpr std::int64_t kStartNs = 1'797'397'800'000'000'000;  // 2026-12-16T05:10:00Z
constexpr std::int64_t kPeriodNs = 200'000'000;

RecorderOptions options(const std::string& root) {
  RecorderOptions o;
  o.root_dir = root;
  o.session_prefix = "run_";
  o.source = "plant_sim";
  o.recorder_parameters = {{"root_dir", root}};
  return o;
}

/// Feeds @p ticks control ticks from @p t0: per tick 10 vehicle states, 2 joint states,
/// a status and a command; ticks in [invalid_from, invalid_to) have an invalid vehicle state.
void feed(Recorder& r, std::int64_t t0, int ticks, int invalid_from = -1, int invalid_to = -1) {
  for (int k = 0; k < ticks; ++k) {
    const std::int64_t t = t0 + k * kPeriodNs;
    for (int i = 0; i < 10; ++i) {
      VehicleStateSample v;
      v.stamp_ns = t - (10 - i) * 20'000'000 + 1;
      v.speed_kmh = 0.1 * k;
      v.valid = !(k >= invalid_from && k < invalid_to);
      r.on_vehicle_state(v.stamp_ns + 1000, v);
    }
    for (int i = 0; i < 2; ++i) {
      JointStateSample j;
      j.stamp_ns = t - (2 - i) * 10'000'000;
      j.names = {"ankle_pitch", "knee"};
      j.position_deg = {10.0 + k, 1.0};
      j.velocity_dps = {0.5, 0.0};
      j.position_from_muscles_deg = {10.5 + k, 1.1};
      r.on_joint_state(j.stamp_ns + 1000, j);
    }
    ControllerStatusSample s;
    s.stamp_ns = t - 1;
    s.mode = "random";
    s.target_kmh = 5;
    s.predicted_kmh = {1, 2, 3};
    r.on_controller_status(t, s);
    JointCommandSample c;
    c.stamp_ns = t;
    c.names = {"ankle_pitch"};
    c.position_deg = {20.0 + k};
    r.on_joint_command(t + 1000, c);
  }
}

TEST(Recorder, AnUnwritableRootDirFailsNamingThePath) {
  ScratchDir dir("recorder_unwritable");
  { std::ofstream(dir / "a_file") << "x"; }
  const std::string root = dir / "a_file/datasets";
  try {
    Recorder r(options(root));
    ADD_FAILURE() << "a root_dir under a regular file was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("root_dir = '" + root + "'"), std::string::npos) << e.what();
  }
}

TEST(Recorder, RejectsABadSourceOrPrefix) {
  ScratchDir dir("recorder_options");
  RecorderOptions o = options(dir.path());
  o.source = "simulator";
  EXPECT_THROW(Recorder{o}, RecorderError);
  o = options(dir.path());
  o.session_prefix = "../escape";
  EXPECT_THROW(Recorder{o}, RecorderError);
}

TEST(Recorder, WritesASessionWhoseFilesHoldEverySampleAndAReadableStream) {
  ScratchDir dir("recorder_session");
  Recorder r(options(dir.path()));
  feed(r, kStartNs - 10 * kPeriodNs, 3);  // before start: remembered, not written
  const std::string session = r.start(kStartNs, kStartNs);
  EXPECT_EQ(session, dir / "run_20261216T051000Z");
  feed(r, kStartNs + kPeriodNs, 30, 10, 13);
  const RecorderStats during = r.stats();
  EXPECT_TRUE(during.recording);
  EXPECT_EQ(during.samples, 30u * (10 + 2 + 1 + 1));
  EXPECT_EQ(during.stream_rows, 27u);
  EXPECT_EQ(during.stream_skipped, 3u);
  r.stop(kStartNs + 31 * kPeriodNs);
  EXPECT_FALSE(r.recording());

  EXPECT_EQ(read_csv(session + "/vehicle_state.csv").rows.size(), 300u);
  EXPECT_EQ(read_csv(session + "/joint_state.csv").rows.size(), 60u);
  EXPECT_EQ(read_csv(session + "/controller_status.csv").rows.size(), 30u);
  EXPECT_EQ(read_csv(session + "/controller_target.csv").rows.size(), 0u);
  const CsvTable commands = read_csv(session + "/joint_command.csv");
  ASSERT_EQ(commands.rows.size(), 30u);
  EXPECT_EQ(commands.rows[0], (std::vector<std::string>{std::to_string(kStartNs + kPeriodNs + 1000),
                                                        std::to_string(kStartNs + kPeriodNs), "ankle_pitch", "20"}));
  const CsvTable joints = read_csv(session + "/joint_state.csv");
  EXPECT_EQ(joints.rows[0][2], "ankle_pitch;knee");
  EXPECT_EQ(joints.rows[0][3], "10;1");

  const std::vector<ddcnet::StreamRow> stream = ddcnet::read_stream_csv(session + "/stream.csv");
  ASSERT_EQ(stream.size(), 27u);
  EXPECT_DOUBLE_EQ(stream[0].time_s, 0.2) << "time since the session start";
  EXPECT_EQ(stream[0].command_deg, 20.0);
  EXPECT_EQ(stream[0].joint_angle_deg, 10.0);
  EXPECT_EQ(stream[0].target_kmh, 5.0);
  EXPECT_EQ(stream[0].acceleration_mps2, 0.0) << "the first row of a session has no difference";
  EXPECT_NEAR(stream[1].acceleration_mps2, 0.1 / 0.2 / 3.6, 1e-12);
  EXPECT_EQ(stream[10].joint_angle_deg, 23.0) << "ticks 10-12 were skipped (invalid vehicle state)";
  EXPECT_EQ(stream[10].acceleration_mps2, 0.0) << "differences restart after the skipped ticks";

  const SessionMetadata m = read_metadata(session + "/metadata.yaml");
  EXPECT_EQ(m.state, "stopped");
  EXPECT_EQ(m.session, "run_20261216T051000Z");
  EXPECT_EQ(m.start_time_ns, kStartNs);
  EXPECT_EQ(m.end_time_ns, kStartNs + 31 * kPeriodNs);
  EXPECT_EQ(m.stream_rows, 27u);
  ASSERT_EQ(m.topics.size(), kTopicCount);
  EXPECT_EQ(m.topics[0].topic, "vehicle/state");
  EXPECT_EQ(m.topics[0].count, 300u);
  EXPECT_EQ(m.recorder_parameters, (NamedValues{{"root_dir", dir.path()}}));
  EXPECT_EQ(m.stream_skipped[1], (std::pair<std::string, std::string>{"invalid_vehicle_state", "3"}));
}

TEST(Recorder, NamesTheSessionAfterTheWallTimeNotTheNodeTime) {
  // Under sim time the node clock reads seconds after 1970; the name says when it was recorded.
  ScratchDir dir("recorder_wall_name");
  Recorder r(options(dir.path()));
  EXPECT_EQ(r.start(2'000'000'000, kStartNs), dir / "run_20261216T051000Z");
}

TEST(Recorder, NeverOverwritesAnExistingSessionAndSplitsIntoANewOne) {
  ScratchDir dir("recorder_names");
  Recorder r(options(dir.path()));
  const std::string first = r.start(kStartNs, kStartNs);
  feed(r, kStartNs + kPeriodNs, 2);
  const std::string second = r.split(kStartNs + 3 * kPeriodNs, kStartNs + 3 * kPeriodNs);  // same second
  EXPECT_EQ(first, dir / "run_20261216T051000Z");
  EXPECT_EQ(second, dir / "run_20261216T051000Z-2");
  feed(r, kStartNs + 4 * kPeriodNs, 3);
  r.stop(kStartNs + 8 * kPeriodNs);
  EXPECT_EQ(read_csv(first + "/joint_command.csv").rows.size(), 2u);
  EXPECT_EQ(read_csv(second + "/joint_command.csv").rows.size(), 3u);
  EXPECT_EQ(read_metadata(first + "/metadata.yaml").state, "stopped");
  EXPECT_EQ(read_metadata(second + "/metadata.yaml").stream_rows, 3u);
  EXPECT_THROW(r.split(kStartNs, kStartNs), RecorderError) << "split while stopped";
  r.start(kStartNs, kStartNs);
  EXPECT_THROW(r.start(kStartNs, kStartNs), RecorderError) << "start while recording";
}

TEST(Recorder, RewritesTheMetadataEveryMetadataPeriod) {
  ScratchDir dir("recorder_metadata_period");
  RecorderOptions o = options(dir.path());
  o.metadata_period_s = 1.0;
  Recorder r(o);
  const std::string session = r.start(kStartNs, kStartNs);
  feed(r, kStartNs + kPeriodNs, 3);
  r.tick(kStartNs + 900'000'000);
  EXPECT_EQ(read_metadata(session + "/metadata.yaml").stream_rows, 0u) << "rewritten before its period";
  r.tick(kStartNs + 1'000'000'000);
  const SessionMetadata m = read_metadata(session + "/metadata.yaml");
  EXPECT_EQ(m.state, "recording");
  EXPECT_EQ(m.stream_rows, 3u);
  EXPECT_EQ(m.end_time_ns, kStartNs + 1'000'000'000);
}

TEST(Recorder, AWriteErrorClosesTheSessionCleanlyAndIsReported) {
  ScratchDir dir("recorder_full");
  Recorder r(options(dir.path()));
  std::vector<std::string> failures;
  r.set_failure_handler([&](const std::string& reason) { failures.push_back(reason); });
  const std::string session = r.start(kStartNs, kStartNs);
  {
    test::FileSizeLimit limit(20'000);  // vehicle_state.csv reaches it first
    for (int k = 0; k < 100 && r.recording(); ++k) feed(r, kStartNs + (k + 1) * kPeriodNs, 1);
  }
  ASSERT_EQ(failures.size(), 1u) << "the failure was not reported exactly once";
  EXPECT_NE(failures[0].find(session + "/vehicle_state.csv: write failed"), std::string::npos) << failures[0];
  EXPECT_FALSE(r.recording());
  const RecorderStats s = r.stats();
  EXPECT_EQ(s.errors, 1u);
  EXPECT_EQ(s.session_dir, "");
  const SessionMetadata m = read_metadata(session + "/metadata.yaml");
  EXPECT_EQ(m.state, "failed");
  EXPECT_EQ(m.last_error, failures[0]);
  // Every file stays readable: at most a torn last line.
  const CsvTable vehicle = read_csv(session + "/vehicle_state.csv");
  EXPECT_GT(vehicle.rows.size(), 0u);
  EXPECT_NO_THROW(ddcnet::read_stream_csv(session + "/stream.csv"));
  // Samples after the failure go nowhere; a new session works.
  feed(r, kStartNs + 200 * kPeriodNs, 1);
  const std::string next = r.start(kStartNs + 201 * kPeriodNs, kStartNs + 201 * kPeriodNs);
  EXPECT_NE(next, session);
}

TEST(Recorder, TheMetadataHoldsTheCoverageOfTheStreamRowsWritten) {
  ScratchDir dir("recorder_coverage");
  RecorderOptions o = options(dir.path());
  o.metadata_period_s = 1.0;
  o.coverage.horizon = 5;
  o.coverage.history_ticks = 2;
  Recorder r(o);
  const std::string session = r.start(kStartNs, kStartNs);
  feed(r, kStartNs + kPeriodNs, 4);
  r.tick(kStartNs + 1'000'000'000);
  const SessionMetadata during = read_metadata(session + "/metadata.yaml");
  EXPECT_EQ(during.coverage.value.rows, 4) << "the rows so far, at every rewrite";
  EXPECT_EQ(during.coverage.value.rows, static_cast<long>(during.stream_rows));
  EXPECT_EQ(during.coverage.value.windows, 0) << "4 rows < history 2 + horizon 5";

  feed(r, kStartNs + 5 * kPeriodNs, 26, 6, 9);  // ticks k = 4..29 overall; 10-12 skipped (invalid)
  r.stop(kStartNs + 31 * kPeriodNs);
  const SessionMetadata m = read_metadata(session + "/metadata.yaml");
  ASSERT_EQ(m.stream_rows, 27u);
  const control::Coverage& c = m.coverage.value;
  EXPECT_EQ(c.rows, 27);
  EXPECT_EQ(c.windows, 27 - 5 - 2);
  // Speeds 0.1·k km/h and commands 20 + k deg for the tick k of each row (both feeds count
  // their k from 0, so the second one's rows are the ticks k = 0..25 of it).
  std::vector<double> speeds, commands;
  for (int k = 0; k < 4; ++k) {
    speeds.push_back(0.1 * k);
    commands.push_back(20.0 + k);
  }
  for (int k = 0; k < 26; ++k) {
    if (k >= 6 && k < 9) continue;
    speeds.push_back(0.1 * k);
    commands.push_back(20.0 + k);
  }
  ASSERT_EQ(speeds.size(), 27u);
  const control::Coverage expected = control::coverage(speeds, commands, o.coverage);
  EXPECT_EQ(c.speed_kmh, expected.speed_kmh);
  EXPECT_EQ(c.command_deg, expected.command_deg);
  EXPECT_EQ(c.window_speed_kmh, expected.window_speed_kmh);
  // By hand: [0, 0.5) holds 0 .. 0.4 of both feeds (4 + 5 rows); [0.5, 2) 0.5 .. 1.9 of the
  // second without the skipped 0.6 .. 0.8 (15 - 3); [2, 4) its 2.0 .. 2.5 (6).
  ASSERT_GE(c.speed_kmh.counts.size(), 3u);
  EXPECT_EQ(c.speed_kmh.counts[0], 9);
  EXPECT_EQ(c.speed_kmh.counts[1], 12);
  EXPECT_EQ(c.speed_kmh.counts[2], 6);
  EXPECT_EQ(c.speed_kmh.total(), 27);
  // And it is the coverage of stream.csv itself.
  std::vector<double> file_speeds, file_commands;
  for (const ddcnet::StreamRow& row : ddcnet::read_stream_csv(session + "/stream.csv")) {
    file_speeds.push_back(row.velocity_kmh);
    file_commands.push_back(row.command_deg);
  }
  EXPECT_EQ(c.speed_kmh, control::coverage(file_speeds, file_commands, o.coverage).speed_kmh);
  EXPECT_EQ(c.command_deg, control::coverage(file_speeds, file_commands, o.coverage).command_deg);
}

TEST(Recorder, ASplitStartsTheCoverageAfresh) {
  ScratchDir dir("recorder_coverage_split");
  Recorder r(options(dir.path()));
  const std::string first = r.start(kStartNs, kStartNs);
  feed(r, kStartNs + kPeriodNs, 6);
  EXPECT_EQ(r.coverage().rows, 6);
  const std::string second = r.split(kStartNs + 7 * kPeriodNs, kStartNs + 7 * kPeriodNs);
  EXPECT_EQ(r.coverage().rows, 0);
  feed(r, kStartNs + 8 * kPeriodNs, 2);
  r.stop(kStartNs + 10 * kPeriodNs);
  EXPECT_EQ(read_metadata(first + "/metadata.yaml").coverage.value.rows, 6);
  EXPECT_EQ(read_metadata(second + "/metadata.yaml").coverage.value.rows, 2);
}

TEST(Recorder, RejectsABadCoverageRuleNamingIt) {
  ScratchDir dir("recorder_coverage_options");
  RecorderOptions o = options(dir.path());
  o.coverage.horizon = 0;
  try {
    Recorder r(o);
    ADD_FAILURE() << "horizon 0 was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("coverage.horizon"), std::string::npos) << e.what();
  }
}

TEST(Recorder, NamesSessionsByUtcTime) {
  EXPECT_EQ(session_name("", 0), "19700101T000000Z");
  EXPECT_EQ(session_name("x_", kStartNs + 999'999'999), "x_20261216T051000Z");
}

}  // namespace
}  // namespace ddc::dataset_recorder
