#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <vector>

#include "control_test_support.hpp"
#include "ddc/control/coverage.hpp"

namespace ddc::control {
namespace {

using test::error_message;

CoverageParams small_bins() {
  CoverageParams p;
  p.speed_edges_kmh = {0.0, 0.5, 2.0, 20.0};
  p.command_edges_deg = {0.0, 25.0, 50.0};
  p.horizon = 2;
  return p;
}

// speeds: −1 below; 0, 0.4 in [0, 0.5); 0.5 in [0.5, 2); 3 and the top edge 20 in [2, 20];
// 25 above. Windows t = 0 … 4 (7 rows, horizon 2) count the first five speeds.
const std::vector<double> kSpeeds = {-1.0, 0.0, 0.4, 0.5, 3.0, 20.0, 25.0};
const std::vector<double> kCommands = {0.0, 10.0, 24.9, 25.0, 50.0, 50.0, 60.0};

TEST(Coverage, CountsRowsIntoHalfOpenBinsWithTheTopEdgeInTheLastBin) {
  const Coverage c = coverage(kSpeeds, kCommands, small_bins());
  EXPECT_EQ(c.rows, 7);
  EXPECT_EQ(c.speed_kmh.counts, (std::vector<long>{2, 1, 2}));
  EXPECT_EQ(c.speed_kmh.below, 1);
  EXPECT_EQ(c.speed_kmh.above, 1);
  EXPECT_EQ(c.command_deg.counts, (std::vector<long>{3, 3}));
  EXPECT_EQ(c.command_deg.above, 1);
  EXPECT_EQ(c.command_deg.total(), 7);
}

TEST(Coverage, CountsWindowsByTheSpeedOfTheirInitialState) {
  CoverageParams p = small_bins();
  Coverage c = coverage(kSpeeds, kCommands, p);
  EXPECT_EQ(c.windows, 5);  // 7 rows − horizon 2
  EXPECT_EQ(c.window_speed_kmh.below, 1);
  EXPECT_EQ(c.window_speed_kmh.counts, (std::vector<long>{2, 1, 1}));
  p.history_ticks = 2;  // windows start at t = 2, as make_windows skips them
  c = coverage(kSpeeds, kCommands, p);
  EXPECT_EQ(c.windows, 3);
  EXPECT_EQ(c.window_speed_kmh.below, 0);
  EXPECT_EQ(c.window_speed_kmh.counts, (std::vector<long>{1, 1, 1}));
}

TEST(Coverage, YamlNestsUnderAKeyAndReadsBackExactly) {
  const std::vector<double> speeds = {0.1, 1.0 / 3.0, 7.25};
  const std::vector<double> commands = {12.5, 13.0, 14.0};
  CoverageParams p = small_bins();
  p.speed_edges_kmh = {0.0, 1.0 / 3.0, 10.0};
  const Coverage c = coverage(speeds, commands, p);
  const YAML::Node root = YAML::Load("dataset: stream.csv\ncoverage:\n" + c.to_yaml(2));
  const YAML::Node y = root["coverage"];
  EXPECT_EQ(y["rows"].as<long>(), 3);
  EXPECT_EQ(y["windows"].as<long>(), 1);
  EXPECT_EQ(y["speed_kmh"]["edges"][1].as<double>(), 1.0 / 3.0);  // round-trip precision
  EXPECT_EQ(y["speed_kmh"]["counts"].as<std::vector<long>>(), c.speed_kmh.counts);
  EXPECT_EQ(y["command_deg"]["counts"].as<std::vector<long>>(), c.command_deg.counts);
  EXPECT_EQ(y["window_speed_kmh"]["below"].as<long>(), 0);
  EXPECT_EQ(y["speed_kmh"]["above"].as<long>(), 0);
}

TEST(Coverage, TextHasALinePerBin) {
  const std::string text = coverage(kSpeeds, kCommands, small_bins()).to_text();
  EXPECT_NE(text.find("rows 7, windows 5\n"), std::string::npos) << text;
  EXPECT_NE(text.find("[0, 0.5)               2        2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("[2, 20]                2        1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("[25, 50]               3\n"), std::string::npos) << text;
}

TEST(Coverage, RejectsBadInputAndBins) {
  EXPECT_EQ(error_message([] { coverage(kSpeeds, std::vector<double>{1.0}); }),
            "coverage: 7 speeds and 1 commands: must be equal");
  CoverageParams p;
  p.speed_edges_kmh = {0.0, 2.0, 2.0};
  EXPECT_EQ(error_message([&] { coverage({}, {}, p); }),
            "coverage.speed_edges_kmh[2] = 2: must be > coverage.speed_edges_kmh[1] (2)");
  const std::vector<double> nan = {std::nan("")};
  EXPECT_EQ(error_message([&] { coverage(nan, std::vector<double>{1.0}); }),
            "coverage: speed_kmh[0] = nan: must be finite");
}

}  // namespace
}  // namespace ddc::control
