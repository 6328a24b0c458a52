// The ddc_train command line: exit codes and messages on bad datasets, and a real run.

#include <gtest/gtest.h>

#include <sstream>

#include "ddc/ddc_train/cli.hpp"
#include "ddc/ddcnet/model.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

using test::TempDir;

constexpr const char* kHeader =
    "time_s,velocity_kmh,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_deg,target_"
    "kmh\n";

struct CliResult {
  int exit_code;
  std::string out, err;
};

CliResult run_cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = ddc_train::run(args, out, err);
  return {code, out.str(), err.str()};
}

TEST(DdcTrainCli, TrainsAndWritesALoadableModel) {
  TempDir dir;
  const std::string data = dir.file("stream.csv");
  const std::string model_path = dir.file("ddc.model");
  test::write_stream(data, test::synthetic_stream(300, 9));
  const CliResult r =
      run_cli({"--dataset", data, "--out", model_path, "--seed", "3", "--epochs", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("epoch    4/4  train "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("windows 270 (train 216, test 54 = newest)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("best epoch "), std::string::npos) << r.out;
  const Model model = load_model(model_path);
  EXPECT_EQ(model.metadata().seed, 3u);
  EXPECT_EQ(model.metadata().epochs, 4);
  EXPECT_EQ(model.metadata().dataset_id.rfind("stream.csv:fnv1a64:", 0), 0u)
      << model.metadata().dataset_id;
  EXPECT_FALSE(model.metadata().created_utc.empty());
}

TEST(DdcTrainCli, RejectsDatasetTooShortForOneWindow) {
  TempDir dir;
  const std::string data = dir.file("short.csv");
  test::write_stream(data, test::synthetic_stream(20, 1));
  const CliResult r = run_cli({"--dataset", data, "--out", dir.file("m")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(data + ":21: only 20 data rows, need at least 31"), std::string::npos)
      << r.err;
}

TEST(DdcTrainCli, RejectsDatasetWithMissingColumn) {
  TempDir dir;
  const std::string data = dir.file("cols.csv");
  test::write_text(data, "time_s,velocity_kmh\n0,1\n");
  const CliResult r = run_cli({"--dataset", data, "--out", dir.file("m")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(data + ":1: header is missing column 'acceleration_mps2'"),
            std::string::npos)
      << r.err;
}

TEST(DdcTrainCli, RejectsDatasetWithNan) {
  TempDir dir;
  const std::string data = dir.file("nan.csv");
  test::write_text(data, std::string(kHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3,4,NaN,6\n");
  const CliResult r = run_cli({"--dataset", data, "--out", dir.file("m")});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(data + ":3: command_deg = 'NaN': must be finite"), std::string::npos)
      << r.err;
}

TEST(DdcTrainCli, RejectsBadUsage) {
  EXPECT_EQ(run_cli({}).exit_code, 2);
  const CliResult r = run_cli({"--dataset", "x.csv", "--out", "m", "--epochs", "ten"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--epochs = 'ten': not a valid number"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("usage: ddc_train"), std::string::npos);
  EXPECT_EQ(run_cli({"--dataset", "x.csv", "--out", "m", "--bogus", "1"}).exit_code, 2);
}

TEST(DdcTrainCli, RejectsBadTrainingOption) {
  TempDir dir;
  const std::string data = dir.file("stream.csv");
  test::write_stream(data, test::synthetic_stream(60, 1));
  const CliResult r = run_cli({"--dataset", data, "--out", dir.file("m"), "--batch-size", "1"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("batch_size = 1: must be >= 2"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace ddc::ddcnet
