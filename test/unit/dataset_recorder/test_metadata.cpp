// metadata.yaml: YAML round trip, atomic rewrite, errors naming the file, controller parameters.
#include <gtest/gtest.h>

#include <fstream>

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
