// trainer_core: dataset validation (bad datasets refused with the reason, one torn final line
// tolerated), training with a cancel flag, atomic model files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ddc/trainer/training_job.hpp"
#include "synthetic_stream.hpp"

namespace ddc::trainer {
namespace {

namespace fs = std::filesystem;

constexpr int kRows = 120;
constexpr int kSmallEpochs = 3;

class TrainingJobTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("trainer_unit_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    shape_.hidden = {16, 8};
    options_.epochs = kSmallEpochs;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write_text(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }
  std::string stream_text(int rows) const {
    const std::string p = path("tmp_stream.csv");
    test::write_stream(p, test::synthetic_stream(rows));
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    fs::remove(p);
    return s.str();
  }
  std::string refusal(const std::string& dataset) const {
    try {
      load_dataset(dataset, shape_, options_);
    } catch (const DatasetError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  ddcnet::NetworkShape shape_;
  ddcnet::TrainOptions options_;
};

TEST_F(TrainingJobTest, AcceptsAStreamCsvAndASessionDirectory) {
  const std::string text = stream_text(kRows);
  const Dataset file = load_dataset(write_text("a.csv", text), shape_, options_);
  EXPECT_EQ(file.rows.size(), static_cast<std::size_t>(kRows));
  EXPECT_FALSE(file.dropped_torn_line);
  EXPECT_EQ(file.id, "a.csv:fnv1a64:" + checksum_hex(text));

  fs::create_directories(dir_ / "session1");
  write_text("session1/stream.csv", text);
  const Dataset session = load_dataset(path("session1"), shape_, options_);
  EXPECT_EQ(session.path, path("session1/stream.csv"));
  EXPECT_EQ(session.id, "session1/stream.csv:fnv1a64:" + checksum_hex(text));
}

TEST_F(TrainingJobTest, RefusesATooShortDatasetWithTheRowCount) {
  const std::string reason = refusal(write_text("short.csv", stream_text(shape_.horizon)));
  EXPECT_NE(reason.find("short.csv"), std::string::npos) << reason;
  EXPECT_NE(reason.find(std::to_string(shape_.horizon)), std::string::npos) << reason;
  // Enough for a window but not for a training split.
  const std::string few = refusal(write_text("few.csv", stream_text(shape_.horizon + 2)));
  EXPECT_NE(few.find("for training after the test split"), std::string::npos) << few;
}

TEST_F(TrainingJobTest, RefusesAMissingColumnNamingIt) {
  std::string text = stream_text(kRows);
  text.replace(text.find(",target_kmh"), 11, "");
  const std::string reason = refusal(write_text("nocol.csv", text));
  EXPECT_NE(reason.find("target_kmh"), std::string::npos) << reason;
  EXPECT_NE(reason.find("nocol.csv:1:"), std::string::npos) << reason;
}

TEST_F(TrainingJobTest, RefusesANanNamingTheLine) {
  std::string text = stream_text(kRows);
  std::size_t line_start = 0;
  for (int line = 1; line < 10; ++line) line_start = text.find('\n', line_start) + 1;  // start of line 10
  const std::size_t comma = text.find(',', line_start);
  text.replace(line_start, comma - line_start, "nan");
  const std::string reason = refusal(write_text("nan.csv", text));
  EXPECT_NE(reason.find("nan.csv:10:"), std::string::npos) << reason;
}

TEST_F(TrainingJobTest, RefusesAMissingFileNamingIt) {
  const std::string reason = refusal(path("missing.csv"));
  EXPECT_NE(reason.find(path("missing.csv")), std::string::npos) << reason;
  EXPECT_NE(refusal(""), "");
}

TEST_F(TrainingJobTest, ToleratesExactlyOneTornFinalLine) {
  const std::string text = stream_text(kRows);
  // A kill in the middle of the last row: its text is there without the '\n'. It would even
  // parse ("0.2" for "0.25...") — dropped all the same.
  const std::string torn = text + "24.2,1.5,0.1,20,0";
  const Dataset d = load_dataset(write_text("torn.csv", torn), shape_, options_);
  EXPECT_TRUE(d.dropped_torn_line);
  EXPECT_EQ(d.rows.size(), static_cast<std::size_t>(kRows));
  // A bad line that is not the torn last one is an error, naming the file (not a temp copy).
  std::string middle = text;
  middle.insert(middle.find('\n', middle.find('\n') + 1) + 1, "1,2\n");
  const std::string reason = refusal(write_text("middle.csv", middle + "24.2,1.5"));
  EXPECT_NE(reason.find("middle.csv:3:"), std::string::npos) << reason;
}

TEST_F(TrainingJobTest, TrainsAndWritesAModelFileThatLoadsBackWithTheSameChecksum) {
  const Dataset d = load_dataset(write_text("a.csv", stream_text(kRows)), shape_, options_);
  std::atomic<bool> cancel{false};
  int reports = 0;
  const TrainedModel t = run_training(d, shape_, options_, cancel, [&](const ddcnet::EpochReport&) { ++reports; });
  EXPECT_EQ(reports, kSmallEpochs);
  EXPECT_EQ(t.epochs_run, kSmallEpochs);
  EXPECT_TRUE(std::isfinite(t.test_loss));
  const std::string file = path(model_file_name(d.id, options_.seed, 1));
  write_model_file(t, file);
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  EXPECT_EQ(bytes.str(), t.bytes);
  EXPECT_EQ(checksum_hex(bytes.str()), t.checksum);
  ASSERT_EQ(t.model.size(), 1);
  EXPECT_TRUE(ddcnet::load_model(file) == t.model.members().front());
  EXPECT_EQ(t.bytes, ddcnet::serialize_model(t.model.members().front())) << "one member = the paper's model file";
}

TEST_F(TrainingJobTest, TrainsAnEnsembleWithConsecutiveSeedsAndWritesTheEnsembleFile) {
  const Dataset d = load_dataset(write_text("a.csv", stream_text(kRows)), shape_, options_);
  options_.seed = 7;
  std::atomic<bool> cancel{false};
  std::vector<int> reports(3, 0);
  const TrainedModel t = run_ensemble_training(d, shape_, options_, 3, cancel, [&](int member, const ddcnet::EpochReport&) {
    ASSERT_GE(member, 0);
    ASSERT_LT(member, 3);
    ++reports[static_cast<std::size_t>(member)];
  });
  EXPECT_EQ(reports, (std::vector<int>{kSmallEpochs, kSmallEpochs, kSmallEpochs}));
  EXPECT_EQ(t.epochs_run, 3 * kSmallEpochs);
  EXPECT_EQ(t.bytes.substr(0, 8), "DDCNETEN");
  EXPECT_EQ(t.checksum, checksum_hex(t.bytes));
  const ddcnet::Ensemble back = ddcnet::deserialize_ensemble(t.bytes, "bytes");
  ASSERT_EQ(back.size(), 3);
  double loss_sum = 0;
  for (int k = 0; k < 3; ++k) {
    const ddcnet::TrainingMetadata& meta = back.members()[static_cast<std::size_t>(k)].metadata();
    EXPECT_EQ(meta.seed, 7u + static_cast<std::uint64_t>(k)) << "member " << k;
    EXPECT_EQ(meta.dataset_id, options_.dataset_id);
    loss_sum += meta.test_loss;
  }
  EXPECT_DOUBLE_EQ(t.test_loss, loss_sum / 3) << "test_loss is the members' mean";
  // Each member is the model a single training with its seed gives.
  ddcnet::TrainOptions second = options_;
  second.seed = 8;
  EXPECT_TRUE(run_training(d, shape_, second, cancel).model.members().front() == back.members()[1]);

  const std::string file = path(model_file_name(d.id, options_.seed, 1));
  write_model_file(t, file);
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  EXPECT_EQ(bytes.str(), t.bytes);
  EXPECT_EQ(ddcnet::load_ensemble(file).size(), 3);
}

TEST_F(TrainingJobTest, AnEnsembleTrainingStopsAtTheNextEpochBoundaryWhenCancelled) {
  const Dataset d = load_dataset(write_text("a.csv", stream_text(kRows)), shape_, options_);
  std::atomic<bool> cancel{false};
  int reports = 0;
  try {
    run_ensemble_training(d, shape_, options_, 3, cancel, [&](int member, const ddcnet::EpochReport& r) {
      ++reports;
      if (member == 1 && r.epoch == 2) cancel = true;
    });
    ADD_FAILURE() << "not cancelled";
  } catch (const TrainingCancelled& e) {
    EXPECT_NE(std::string(e.what()).find("ensemble member 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(reports, kSmallEpochs + 2);
}

TEST_F(TrainingJobTest, AnEnsembleSizeOutOfRangeIsNamed) {
  const Dataset d = load_dataset(write_text("a.csv", stream_text(kRows)), shape_, options_);
  std::atomic<bool> cancel{false};
  for (const int members : {0, kMaxTrainedMembers + 1}) {
    try {
      run_ensemble_training(d, shape_, options_, members, cancel);
      ADD_FAILURE() << members << " accepted";
    } catch (const TrainerError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("ensemble_members = " + std::to_string(members), 0), 0u) << e.what();
    }
  }
}

TEST_F(TrainingJobTest, StopsAtTheNextEpochBoundaryWhenCancelled) {
  const Dataset d = load_dataset(write_text("a.csv", stream_text(kRows)), shape_, options_);
  std::atomic<bool> cancel{false};
  int reports = 0;
  options_.epochs = 50;
  EXPECT_THROW(run_training(d, shape_, options_, cancel,
                            [&](const ddcnet::EpochReport& r) {
                              ++reports;
                              if (r.epoch == 2) cancel = true;
                            }),
               TrainingCancelled);
  EXPECT_EQ(reports, 2);
}

TEST_F(TrainingJobTest, AnUnwritableModelDirIsNamed) {
  write_text("a_file", "x");
  const std::string dir = path("a_file/models");
  try {
    check_model_dir(dir);
    ADD_FAILURE() << "a model_dir under a regular file was accepted";
  } catch (const TrainerError& e) {
    EXPECT_NE(std::string(e.what()).find("model_dir = '" + dir + "'"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(check_model_dir(path("models")));
  EXPECT_TRUE(fs::is_directory(path("models")));
}

TEST_F(TrainingJobTest, NamesModelFilesByDatasetSeedAndVersion) {
  EXPECT_EQ(model_file_name("a.csv:fnv1a64:0123456789abcdef", 7, 3), "ddcnet_0123456789abcdef_s7_v3.model");
  EXPECT_EQ(utc_text(1'797'397'800'000'000'000), "2026-12-16T05:10:00Z");
}

}  // namespace
}  // namespace ddc::trainer
