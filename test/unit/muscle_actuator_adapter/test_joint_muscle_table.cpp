// Joint-to-muscle table: interpolation, inverse, file format and its error messages.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/plant/geometry.hpp"

namespace ddc::muscle {
namespace {

/// Two muscles, three rows; values chosen so interpolation can be checked by hand.
JointMuscleTable hand_table() {
  return JointMuscleTable({"a", "b"}, {0.0, 10.0, 20.0}, {{1.0, 2.0}, {2.0, 1.0}, {4.0, 0.5}});
}

/// The shipped kind of table: nominal plant geometry every 1° over the joint range.
JointMuscleTable nominal_table() {
  const plant::PlantParams p = plant::load_plant_params(std::string(DDC_CONFIG_DIR) + "/plant.yaml");
  std::vector<double> angles;
  std::vector<std::vector<double>> lengths;
  for (double a = p.ankle.limit_min_deg; a <= p.ankle.limit_max_deg + 1e-9; a += 1.0) {
    angles.push_back(a);
    std::vector<double> row;
    for (int k = 0; k < plant::kMuscleCount; ++k) row.push_back(plant::nominal_path_length_m(p, k, a));
    lengths.push_back(row);
  }
  return JointMuscleTable({"tibialis_anterior", "soleus", "gastrocnemius"}, angles, lengths);
}

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("jmt_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(path_), {}));
  }

 private:
  std::filesystem::path path_;
};

std::string load_error(const std::string& path) {
  try {
    JointMuscleTable::load(path);
  } catch (const TableError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kGoodHeader = "muscles: [a, b]\nrows:\n";

TEST(JointMuscleTable, InterpolatesLinearlyBetweenRows) {
  const JointMuscleTable t = hand_table();
  std::array<double, 2> out{};
  t.lengths_m(5.0, out);
  EXPECT_DOUBLE_EQ(out[0], 1.5);
  EXPECT_DOUBLE_EQ(out[1], 1.5);
  t.lengths_m(15.0, out);
  EXPECT_DOUBLE_EQ(out[0], 3.0);
  EXPECT_DOUBLE_EQ(out[1], 0.75);
  t.lengths_m(20.0, out);
  EXPECT_DOUBLE_EQ(out[0], 4.0);
  EXPECT_DOUBLE_EQ(out[1], 0.5);
}

TEST(JointMuscleTable, ClampsOutsideItsRange) {
  const JointMuscleTable t = hand_table();
  std::array<double, 2> out{};
  t.lengths_m(-30.0, out);
  EXPECT_EQ(out, (std::array<double, 2>{1.0, 2.0}));
  t.lengths_m(99.0, out);
  EXPECT_EQ(out, (std::array<double, 2>{4.0, 0.5}));
  EXPECT_EQ(t.min_angle_deg(), 0.0);
  EXPECT_EQ(t.max_angle_deg(), 20.0);
}

TEST(JointMuscleTable, InverseIsExactOnTableRows) {
  const JointMuscleTable t = hand_table();
  EXPECT_EQ(t.angle_from_lengths_deg(std::array<double, 2>{2.0, 1.0}), 10.0);
  EXPECT_EQ(t.angle_from_lengths_deg(std::array<double, 2>{4.0, 0.5}), 20.0);
}

TEST(JointMuscleTable, InverseProjectsOffCurvePointsByLeastSquares) {
  const JointMuscleTable t = hand_table();
  // Segment 0..10 runs along (1, −1) from (1, 2); (1.5, 1.5) + (0.1, 0.1) is perpendicular to it.
  EXPECT_NEAR(t.angle_from_lengths_deg(std::array<double, 2>{1.6, 1.6}), 5.0, 1e-12);
  // Beyond the last row: the nearest point is the end.
  EXPECT_EQ(t.angle_from_lengths_deg(std::array<double, 2>{9.0, 0.0}), 20.0);
}

TEST(JointMuscleTable, RoundTripAngleLengthsAngleOnNominalGeometry) {
  const JointMuscleTable t = nominal_table();
  std::array<double, 3> lengths{};
  double worst_exact = 0;
  double worst_noisy = 0;
  for (double a = -20.0; a <= 55.0; a += 0.37) {
    t.lengths_m(a, lengths);
    worst_exact = std::max(worst_exact, std::abs(t.angle_from_lengths_deg(lengths) - a));
    for (std::size_t k = 0; k < lengths.size(); ++k) lengths[k] += (k % 2 ? -1 : 1) * 1e-5;  // 10 µm
    worst_noisy = std::max(worst_noisy, std::abs(t.angle_from_lengths_deg(lengths) - a));
  }
  EXPECT_LT(worst_exact, 1e-9);
  EXPECT_LT(worst_noisy, 0.05) << "10 µm of length error is a few hundredths of a degree";
}

TEST(JointMuscleTable, SaveLoadRoundTripsExactlyAndAtomically) {
  TempDir dir;
  const JointMuscleTable t = nominal_table();
  const std::string path = dir.file("table.yaml");
  t.save(path);
  EXPECT_EQ(dir.entries(), 1u) << "no temporary file left behind";
  const JointMuscleTable back = JointMuscleTable::load(path);
  ASSERT_EQ(back.angles_deg().size(), t.angles_deg().size());
  for (std::size_t r = 0; r < t.angles_deg().size(); ++r) {
    EXPECT_EQ(back.angles_deg()[r], t.angles_deg()[r]);
    for (std::size_t m = 0; m < 3; ++m) EXPECT_EQ(back.row_lengths_m(r)[m], t.row_lengths_m(r)[m]);
  }
  EXPECT_EQ(back.muscle_names()[2], "gastrocnemius");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("ddc_experiment make-table"), std::string::npos) << "header says how it was made";
}

TEST(JointMuscleTable, RejectsNonMonotonicAnglesWithLine) {
  TempDir dir;
  const std::string path = dir.write("t.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n  - [10, 2, 1]\n  - [10, 3, 1]\n");
  const std::string msg = load_error(path);
  EXPECT_NE(msg.find(path + ":5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("increase strictly"), std::string::npos) << msg;
}

TEST(JointMuscleTable, RejectsTooFewRows) {
  TempDir dir;
  const std::string path = dir.write("t.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n");
  const std::string msg = load_error(path);
  EXPECT_NE(msg.find(path + ":2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at least 2 rows"), std::string::npos) << msg;
}

TEST(JointMuscleTable, RejectsRowWidthMismatchWithLine) {
  TempDir dir;
  const std::string path = dir.write("t.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n  - [10, 2]\n");
  const std::string msg = load_error(path);
  EXPECT_NE(msg.find(path + ":4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("row must be [angle_deg, 2 lengths]"), std::string::npos) << msg;
}

TEST(JointMuscleTable, RejectsNonFiniteAndNonNumericValues) {
  TempDir dir;
  const std::string nan_path = dir.write("nan.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n  - [10, .nan, 1]\n");
  const std::string nan_msg = load_error(nan_path);
  EXPECT_NE(nan_msg.find(nan_path + ":4:"), std::string::npos) << nan_msg;
  EXPECT_NE(nan_msg.find("must be finite"), std::string::npos) << nan_msg;
  const std::string word_path = dir.write("word.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n  - [ten, 2, 1]\n");
  EXPECT_NE(load_error(word_path).find(word_path + ":4:"), std::string::npos);
}

TEST(JointMuscleTable, RejectsMalformedYamlUnknownKeysAndMissingFile) {
  TempDir dir;
  const std::string bad = dir.write("bad.yaml", "muscles: [a, b\nrows:\n");
  EXPECT_NE(load_error(bad).find(bad + ":"), std::string::npos);
  EXPECT_NE(load_error(bad).find("malformed YAML"), std::string::npos);
  const std::string extra = dir.write("extra.yaml", std::string(kGoodHeader) + "  - [0, 1, 2]\n  - [10, 2, 1]\nscale: 2\n");
  EXPECT_NE(load_error(extra).find(extra + ":5: unknown key 'scale'"), std::string::npos) << load_error(extra);
  const std::string no_rows = dir.write("norows.yaml", "muscles: [a, b]\n");
  EXPECT_NE(load_error(no_rows).find("missing key 'rows'"), std::string::npos);
  EXPECT_NE(load_error(dir.file("absent.yaml")).find("cannot open"), std::string::npos);
}

TEST(JointMuscleTable, ConstructorValidatesLikeLoad) {
  EXPECT_THROW(JointMuscleTable({"a"}, {0.0}, {{1.0}}), TableError);
  EXPECT_THROW(JointMuscleTable({"a"}, {0.0, 0.0}, {{1.0}, {2.0}}), TableError);
  EXPECT_THROW(JointMuscleTable({"a", "b"}, {0.0, 1.0}, {{1.0, 2.0}, {2.0}}), TableError);
  EXPECT_THROW(JointMuscleTable({"a", "a"}, {0.0, 1.0}, {{1.0, 2.0}, {2.0, 1.0}}), TableError);
  EXPECT_THROW(JointMuscleTable({"a"}, {0.0, 1.0}, {{1.0}, {-2.0}}), TableError);
}

TEST(JointMuscleTable, SizeMismatchIsAnError) {
  const JointMuscleTable t = hand_table();
  std::array<double, 3> three{};
  EXPECT_THROW(t.lengths_m(1.0, three), std::invalid_argument);
  EXPECT_THROW(t.angle_from_lengths_deg(three), std::invalid_argument);
}

TEST(MuscleCommandMapper, CommandIsTableMinusPretensionAtTheClampedAngle) {
  const MuscleCommandMapper mapper(hand_table(), {0.1, 0.2});
  std::array<double, 2> out{};
  mapper.command_lengths_m(5.0, out);
  EXPECT_DOUBLE_EQ(out[0], 1.4);
  EXPECT_DOUBLE_EQ(out[1], 1.3);
  mapper.command_lengths_m(50.0, out);
  EXPECT_DOUBLE_EQ(out[0], 3.9);
  EXPECT_DOUBLE_EQ(out[1], 0.3);
  mapper.command_lengths_m(12.5, out);
  EXPECT_NEAR(mapper.angle_from_command_deg(out), 12.5, 1e-12);
  EXPECT_THROW(MuscleCommandMapper(hand_table(), {0.1}), std::invalid_argument);
}

}  // namespace
}  // namespace ddc::muscle
