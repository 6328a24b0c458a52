// config/plant.yaml loading, validation and --set overrides.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "ddc/plant/plant.hpp"

namespace ddc::plant {
namespace {

const std::string kConfigPath = std::string(DDC_CONFIG_DIR) + "/plant.yaml";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Line number (1-based) of the first line of `text` matching `pattern`.
int line_of(const std::string& text, const std::string& pattern) {
  std::istringstream in(text);
  std::string line;
  const std::regex re(pattern);
  for (int n = 1; std::getline(in, line); ++n) {
    if (std::regex_search(line, re)) return n;
  }
  return -1;
}

/// Writes the reference file with one regex substitution to a temp file; returns its path.
class EditedConfig {
 public:
  EditedConfig(const std::string& pattern, const std::string& replacement) {
    const std::string original = read_file(kConfigPath);
    text_ = std::regex_replace(original, std::regex(pattern), replacement, std::regex_constants::format_first_only);
    EXPECT_NE(text_, original) << "pattern " << pattern << " did not match";
    path_ = (std::filesystem::temp_directory_path() /
             ("plant_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".yaml"))
                .string();
    std::ofstream(path_) << text_;
  }
  ~EditedConfig() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }
  const std::string& text() const { return text_; }

 private:
  std::string path_;
  std::string text_;
};

/// The PlantConfigError message load_plant_params throws for `path` ("" if none).
std::string load_error(const std::string& path) {
  try {
    load_plant_params(path);
  } catch (const PlantConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PlantParams, ReferenceFileLoads) {
  const PlantParams p = load_plant_params(kConfigPath);
  EXPECT_EQ(p.sim.dt, 0.001);
  EXPECT_EQ(p.coms.delay, 0.5);
  EXPECT_EQ(p.muscles.sign[0], 1.0);
  EXPECT_EQ(p.sensors.encoder_bits, 12);
}

TEST(PlantParams, RejectsMissingFile) {
  EXPECT_NE(load_error("/nonexistent/plant.yaml").find("/nonexistent/plant.yaml"), std::string::npos);
}

TEST(PlantParams, RejectsMissingKeyNamingIt) {
  EditedConfig cfg(R"(\n  lag: [^\n]*)", "");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("missing key 'coms.lag'"), std::string::npos) << msg;
  EXPECT_NE(msg.find(cfg.path() + ":" + std::to_string(line_of(cfg.text(), "^coms:"))), std::string::npos) << msg;
}

TEST(PlantParams, RejectsUnknownKeyWithItsLine) {
  EditedConfig cfg(R"(\n  lag: )", "\n  lagg: 1.0\n  lag: ");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("unknown key 'coms.lagg'"), std::string::npos) << msg;
  EXPECT_NE(msg.find(cfg.path() + ":" + std::to_string(line_of(cfg.text(), "lagg:"))), std::string::npos) << msg;
}

TEST(PlantParams, RejectsNegativeInertiaWithKeyAndLine) {
  EditedConfig cfg(R"(inertia: 0.02 )", "inertia: -0.02 ");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("ankle.inertia = -0.02: must be > 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find(cfg.path() + ":" + std::to_string(line_of(cfg.text(), "inertia: -0.02"))), std::string::npos) << msg;
}

TEST(PlantParams, RejectsZeroWireStiffness) {
  EditedConfig cfg(R"(k_wire: 55000.0)", "k_wire: 0");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("muscles.k_wire = 0: must be > 0"), std::string::npos) << msg;
  EXPECT_NE(msg.find(":" + std::to_string(line_of(cfg.text(), "k_wire: 0"))), std::string::npos) << msg;
}

TEST(PlantParams, RejectsNonPositiveTimeStep) {
  EditedConfig cfg(R"(dt: 0.001)", "dt: 0");
  EXPECT_NE(load_error(cfg.path()).find("sim.dt = 0: must be > 0"), std::string::npos);
}

TEST(PlantParams, RejectsMinNotBelowMax) {
  EditedConfig cfg(R"(limit_min_deg: -20.0)", "limit_min_deg: 60.0");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("ankle.limit_min_deg = 60: must be < ankle.limit_max_deg"), std::string::npos) << msg;
}

TEST(PlantParams, RejectsTimeStepTooCoarseForTheStiffWire) {
  EditedConfig cfg(R"(dt: 0.001)", "dt: 0.01");
  const std::string msg = load_error(cfg.path());
  EXPECT_NE(msg.find("sim.dt = 0.01: too coarse"), std::string::npos) << msg;
}

TEST(PlantParams, RejectsWrongListLengthAndNonNumbers) {
  {
    EditedConfig cfg(R"(r0: \[0.035, 0.045, 0.048\])", "r0: [0.035, 0.045]");
    EXPECT_NE(load_error(cfg.path()).find("muscles.r0: expected a list of 3"), std::string::npos);
  }
  {
    EditedConfig cfg(R"(delay: 0.5 )", "delay: soon ");
    EXPECT_NE(load_error(cfg.path()).find("coms.delay = 'soon': not a number"), std::string::npos);
  }
  {
    EditedConfig cfg(R"(delay: 0.5 )", "delay: .nan ");
    EXPECT_NE(load_error(cfg.path()).find("coms.delay = .nan: must be finite"), std::string::npos);
  }
}

TEST(PlantParams, RejectsDuplicateKey) {
  EditedConfig cfg(R"(\n  lag: )", "\n  lag: 0.2\n  lag: ");
  EXPECT_NE(load_error(cfg.path()).find("duplicate key 'coms.lag'"), std::string::npos);
}

TEST(PlantParams, OverrideSetsScalarsListsAndElements) {
  PlantParams p = load_plant_params(kConfigPath);
  apply_override(p, "coms.delay", "0.6");
  EXPECT_EQ(p.coms.delay, 0.6);
  apply_override(p, "body_image_error.r_scale", "[0, 0, 0]");
  EXPECT_EQ(p.body_image_error.r_scale, (PerMuscle{0, 0, 0}));
  apply_override(p, "body_image_error.l_offset[2]", "0.0005");
  EXPECT_EQ(p.body_image_error.l_offset[2], 0.0005);
  apply_override(p, "sensors.encoder_bits", "14");
  EXPECT_EQ(p.sensors.encoder_bits, 14);
}

TEST(PlantParams, OverrideRejectsUnknownKeyBadNumberAndImpossibleValue) {
  PlantParams p = load_plant_params(kConfigPath);
  const PlantParams before = p;
  auto error_of = [&](const std::string& key, const std::string& value) -> std::string {
    try {
      apply_override(p, key, value);
    } catch (const PlantConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("coms.dealy", "0.6").find("unknown plant parameter 'coms.dealy'"), std::string::npos);
  EXPECT_NE(error_of("coms.delay", "abc").find("coms.delay = 'abc': not a number"), std::string::npos);
  EXPECT_NE(error_of("coms.inertia", "-1").find("coms.inertia = -1: must be > 0"), std::string::npos);
  EXPECT_NE(error_of("muscles.r0[3]", "0.1").find("index must be < 3"), std::string::npos);
  EXPECT_NE(error_of("sensors.encoder_bits", "12.5").find("must be an integer"), std::string::npos);
  EXPECT_EQ(p.coms.delay, before.coms.delay) << "a rejected override changes nothing";
  EXPECT_EQ(p.coms.inertia, before.coms.inertia);
}

TEST(PlantParams, PlantConstructorRejectsInvalidParameters) {
  PlantParams p = load_plant_params(kConfigPath);
  p.ankle.inertia = -1;
  EXPECT_THROW(Plant(p, 1), PlantConfigError);
}

}  // namespace
}  // namespace ddc::plant
