// metadata.yaml: YAML round trip, atomic rewrite, errors naming the file, controller parameters.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "ddc/control/coverage.hpp"

#include "ddc/dataset_recorder/files.hpp"
#include "ddc/dataset_recorder/metadata.hpp"
#include "recorder_test_util.hpp"

namespace ddc::dataset_recorder {
namespace {

using test::ScratchDir;

SessionMetadata example() {
  SessionMetadata m;
  m.session = "run_20261216T051000Z";
  m.state = "recording";
  m.source = "plant_sim";
  m.start_time_ns = 1'797'397'800'000'000'000;
  m.end_time_ns = 1'797'397'805'123'456'789;
  m.topics = {{"vehicle/state", "vehicle_state.csv", 250}, {"musashi/joint_command", "joint_command.csv", 25}};
  m.stream_rows = 24;
  m.stream_skipped = {{"no_vehicle_state", "1"}, {"invalid_vehicle_state", "0"}};
  m.rows_without_target = 3;
  m.control_period_s = 0.2;
  m.errors = 1;
  m.last_error = "x.csv: write failed: No space left on device";
  m.controller_params_file = "config/controller.yaml";
  m.controller_parameters = {{"mode", "random"}, {"pid1.kp", "0.5"}, {"names", "[\"a\", \"b\"]"}};
  m.recorder_parameters = {{"root_dir", "datasets: with a colon"}, {"auto_start", "true"}};
  return m;
}

TEST(SessionMetadata, RoundTripsThroughYaml) {
  const SessionMetadata m = example();
  EXPECT_EQ(parse_metadata(to_yaml(m), "test"), m);
}

/// example() with the coverage of a small stream (edges and speeds that are not short decimals,
/// so the round trip must be exact).
SessionMetadata example_with_coverage() {
  SessionMetadata m = example();
  control::CoverageParams p;
  p.speed_edges_kmh = {0.0, 1.0 / 3.0, 2.0, 1e-3 + 4.0};
  p.horizon = 3;
  p.history_ticks = 1;
  const std::vector<double> speeds = {0.0, 0.1, 1.0 / 3.0, 2.5, 3.99, 7.0, -0.5, 1.5};
  const std::vector<double> commands = {12.0, 14.5, 20.0, 25.0, 49.0, 50.0, 51.0, 0.0};
  m.coverage.value = control::coverage(speeds, commands, p);
  return m;
}

TEST(SessionMetadata, RoundTripsWithItsCoverage) {
  const SessionMetadata m = example_with_coverage();
  ASSERT_EQ(m.coverage.value.rows, 8);
  ASSERT_EQ(m.coverage.value.windows, 4);
  const std::string text = to_yaml(m);
  EXPECT_NE(text.find("\ncoverage:\n  rows: 8\n  windows: 4\n"), std::string::npos) << text;
  const SessionMetadata back = parse_metadata(text, "test");
  EXPECT_EQ(back, m);
  EXPECT_EQ(back.coverage.value.speed_kmh.edges[1], 1.0 / 3.0) << "exact, not rounded";
  EXPECT_EQ(back.coverage.value.speed_kmh.below, 1);
  EXPECT_EQ(back.coverage.value.speed_kmh.above, 1);
  EXPECT_EQ(back.coverage.value.command_deg.above, 1);
  SessionMetadata other = m;
  other.coverage.value.window_speed_kmh.counts[0] += 1;
  EXPECT_NE(parse_metadata(text, "test"), other) << "coverage takes part in the comparison";
}

TEST(SessionMetadata, AnOlderSessionWithoutCoverageStillParses) {
  const SessionMetadata m = example_with_coverage();
  std::string text = to_yaml(m);
  const std::size_t at = text.find("\ncoverage:");
  ASSERT_NE(at, std::string::npos);
  text.resize(at + 1);  // the metadata.yaml of a session recorded before coverage existed
  const SessionMetadata back = parse_metadata(text, "old/metadata.yaml");
  EXPECT_EQ(back.coverage, SessionCoverage{}) << "empty coverage";
  EXPECT_EQ(back.coverage.value.rows, 0);
  SessionMetadata without = m;
  without.coverage = {};
  EXPECT_EQ(back, without) << "everything else as before";
}

TEST(SessionMetadata, ABadCoverageIsNamedWithTheSource) {
  std::string text = to_yaml(example_with_coverage());
  const std::size_t at = text.find("  command_deg:\n    edges: [");
  ASSERT_NE(at, std::string::npos) << text;
  text.insert(at + std::string("  command_deg:\n    edges: [").size(), "-5, ");  // one edge too many
  try {
    parse_metadata(text, "some/metadata.yaml");
    ADD_FAILURE() << "counts that do not fit the edges were accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("some/metadata.yaml: key 'coverage.command_deg'"), std::string::npos)
        << e.what();
  }
  std::string no_rows = to_yaml(example_with_coverage());
  no_rows.replace(no_rows.find("  rows: 8"), 9, "  rowz: 8");
  EXPECT_THROW(parse_metadata(no_rows, "m"), RecorderError);
}

TEST(SessionMetadata, IsWrittenAtomicallyAndReadBack) {
  ScratchDir dir("metadata_file");
  SessionMetadata m = example();
  write_file_atomically(dir / "metadata.yaml", to_yaml(m));
  m.state = "stopped";
  m.stream_rows = 30;
  write_file_atomically(dir / "metadata.yaml", to_yaml(m));
  EXPECT_EQ(read_metadata(dir / "metadata.yaml"), m);
}

TEST(SessionMetadata, AMissingKeyIsNamedWithTheSource) {
  std::string text = to_yaml(example());
  const std::size_t at = text.find("source:");
  text.replace(at, 6, "origin");
  try {
    parse_metadata(text, "some/metadata.yaml");
    ADD_FAILURE() << "metadata without 'source' was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("some/metadata.yaml: missing key 'source'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_metadata("{unclosed", "m"), RecorderError);
  EXPECT_THROW(read_metadata("/nonexistent_ddc_dir/metadata.yaml"), RecorderError);
}

TEST(LoadNodeParameters, ReadsTheNodesEntryWithWildcardDefaultsFirst) {
  ScratchDir dir("node_params");
  {
    std::ofstream out(dir / "controller.yaml");
    out << "/**:\n  ros__parameters:\n    use_sim_time: false\n    mode: idle\n"
           "controller:\n  ros__parameters:\n    mode: random\n    pid1:\n      kp: 0.5\n"
           "other:\n  ros__parameters:\n    x: 1\n";
  }
  const NamedValues values = load_node_parameters(dir / "controller.yaml", "controller");
  EXPECT_EQ(values, (NamedValues{{"use_sim_time", "false"}, {"mode", "random"}, {"pid1.kp", "0.5"}}));
  try {
    load_node_parameters(dir / "missing.yaml", "controller");
    ADD_FAILURE() << "a missing file was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find(dir / "missing.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ddc::dataset_recorder
