// End to end: ddc_experiment's protocol, outputs, determinism, errors, make-table and
// tune-pid, the sweeps (--jobs, --shard, merge), through the real binary; plus the pieces of
// its library the CLI cannot isolate.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "ddc/control/metrics.hpp"
#include "ddc/controller/controller_params.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/experiment/family.hpp"
#include "ddc/experiment/plant_setup.hpp"
#include "ddc/experiment/parallel.hpp"
#include "ddc/experiment/plots.hpp"
#include "ddc/experiment/results.hpp"
#include "ddc/experiment/tune_pid.hpp"
#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/plant/geometry.hpp"
#include "ddc/plant/params.hpp"

namespace {

namespace fs = std::filesystem;
namespace exp = ddc::experiment;

constexpr int kFewEpochs = 5;
constexpr std::size_t kExplorationRows = 300;  // 60 s at 5 Hz
constexpr std::size_t kRunRows = 200;          // 40 s at 5 Hz
// results.json carries exp::kResultDigits significant digits.
constexpr double kResultTolerance = 1e-8;
const std::vector<std::string> kControllers = {"pid1", "pid2", "ddc"};
const std::vector<double> kTargets = {5.0, 10.0};

struct Outcome {
  int status;
  std::string out;
  std::string err;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A fresh directory per test and process under the test temp dir (ctest runs each test in
/// its own process, possibly in parallel), removed when the test ends.
class Scratch {
 public:
  explicit Scratch(const std::string& name)
      : dir_(fs::path(testing::TempDir()) /
             ("ddc_e2e_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
};

Outcome run(const std::string& args, const fs::path& dir) {
  const std::string out = (dir / "stdout.txt").string();
  const std::string err = (dir / "stderr.txt").string();
  const std::string command =
      std::string(DDC_EXPERIMENT_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int raw = std::system(command.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
}

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

/// Reads a CSV with a header into columns by name.
std::map<std::string, std::vector<double>> read_columns(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string field;
    for (const std::string& name : names) {
      std::getline(row, field, ',');
      columns[name].push_back(std::stod(field));
    }
  }
  return columns;
}

/// One full run with few epochs, shared by the tests that only read its outputs.
class ExperimentRun : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new Scratch("run");
    outcome_ = new Outcome(run("run --seed 3 --epochs " + std::to_string(kFewEpochs) +
                                   " --out " + dir().string(),
                               dir()));
  }
  static void TearDownTestSuite() {
    delete outcome_;
    delete scratch_;
  }
  static const fs::path& dir() { return scratch_->path(); }
  static const Outcome& outcome() { return *outcome_; }

 private:
  static Scratch* scratch_;
  static Outcome* outcome_;
};
Scratch* ExperimentRun::scratch_ = nullptr;
Outcome* ExperimentRun::outcome_ = nullptr;

TEST_F(ExperimentRun, FinishesAndPrintsTheTable) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  EXPECT_NE(outcome().out.find("Tconv20% s"), std::string::npos) << outcome().out;
  for (const std::string& c : kControllers) {
    EXPECT_NE(outcome().out.find(c), std::string::npos) << outcome().out;
  }
}

TEST_F(ExperimentRun, ReportsOneProgressLinePerPhaseAndEpochBatch) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  EXPECT_NE(outcome().err.find("exploration: 60.0 s, 300 samples"), std::string::npos);
  EXPECT_NE(outcome().err.find("training: epoch 5/5"), std::string::npos) << outcome().err;
  EXPECT_NE(outcome().err.find("run ddc_10kmh:"), std::string::npos);
}

TEST_F(ExperimentRun, ResultsJsonHasEveryControllerAtEveryTarget) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  const YAML::Node root = YAML::LoadFile((dir() / "results.json").string());
  const YAML::Node runs = root["runs"];
  ASSERT_EQ(runs.size(), kControllers.size() * kTargets.size());
  std::size_t i = 0;
  for (double target : kTargets) {
    for (const std::string& controller : kControllers) {
      const YAML::Node r = runs[i++];
      EXPECT_EQ(r["controller"].as<std::string>(), controller);
      EXPECT_EQ(r["target_kmh"].as<double>(), target);
      for (const char* key : {"t_conv_20_s", "t_conv_10_s", "rms_kmh"}) {
        ASSERT_TRUE(r[key]) << key;
        if (!r[key].IsNull()) {
          EXPECT_GE(r[key].as<double>(), 0.0) << key;
        }
      }
      EXPECT_GE(r["overshoot_pct"].as<double>(), 0.0);
      EXPECT_GT(r["command_tv_deg"].as<double>(), 0.0);
    }
  }
}

TEST_F(ExperimentRun, ResultsAreTheMetricsOfTheRecordedSpeedFrames) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  const YAML::Node runs = YAML::LoadFile((dir() / "results.json").string())["runs"];
  for (const YAML::Node& r : runs) {
    const std::string name =
        exp::run_name(r["controller"].as<std::string>(), r["target_kmh"].as<double>());
    auto frames = read_columns((dir() / (name + "_frames.csv")).string());
    const double target = r["target_kmh"].as<double>();
    const auto t20 = ddc::control::t_conv(frames["time_s"], frames["speed_kmh"], target, 0.2);
    ASSERT_EQ(r["t_conv_20_s"].IsNull(), !t20.has_value()) << name;
    if (t20) {
      EXPECT_NEAR(r["t_conv_20_s"].as<double>(), *t20, kResultTolerance * *t20) << name;
    }
    const double overshoot = ddc::control::overshoot_pct(frames["speed_kmh"], target);
    EXPECT_NEAR(r["overshoot_pct"].as<double>(), overshoot, kResultTolerance * overshoot) << name;
    const auto stream = ddc::ddcnet::read_stream_csv((dir() / (name + ".csv")).string());
    std::vector<double> commands;
    for (const auto& row : stream) commands.push_back(row.command_deg);
    const double tv = ddc::control::total_variation(commands);
    EXPECT_NEAR(r["command_tv_deg"].as<double>(), tv, kResultTolerance * tv) << name;
  }
}

TEST_F(ExperimentRun, ResultsCsvHasTheSameRows) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  const std::string csv = (dir() / "results.csv").string();
  EXPECT_EQ(first_line(csv),
            "controller,target_kmh,t_conv_20_s,t_conv_10_s,overshoot_pct,rms_kmh,command_tv_deg");
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::size_t rows = 0;
  for (; std::getline(in, line); ++rows) {
    EXPECT_EQ(line.rfind(kControllers[rows % 3] + ",", 0), 0u) << line;
  }
  EXPECT_EQ(rows, kControllers.size() * kTargets.size());
}

TEST_F(ExperimentRun, WritesStreamCsvsInTheTrainersFormat) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  const auto exploration = ddc::ddcnet::read_stream_csv((dir() / "exploration.csv").string());
  ASSERT_EQ(exploration.size(), kExplorationRows);
  EXPECT_EQ(first_line((dir() / "exploration.csv").string()), ddc::ddcnet::kStreamCsvHeader);
  for (std::size_t k = 0; k < exploration.size(); ++k) {
    EXPECT_NEAR(exploration[k].time_s, 0.2 * static_cast<double>(k), 1e-9);
  }
  for (double target : kTargets) {
    for (const std::string& controller : kControllers) {
      const std::string path = (dir() / (exp::run_name(controller, target) + ".csv")).string();
      const auto rows = ddc::ddcnet::read_stream_csv(path);
      ASSERT_EQ(rows.size(), kRunRows) << path;
      EXPECT_EQ(rows.front().velocity_kmh, 0.0) << path << ": a run starts from rest";
      EXPECT_EQ(rows.front().acceleration_mps2, 0.0) << path;
      for (const auto& row : rows) ASSERT_EQ(row.target_kmh, target) << path;
    }
  }
}

TEST_F(ExperimentRun, ExplorationMovesTheCar) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  const auto rows = ddc::ddcnet::read_stream_csv((dir() / "exploration.csv").string());
  double top = 0;
  for (const auto& row : rows) top = std::max(top, row.velocity_kmh);
  EXPECT_GT(top, 5.0) << "60 s of Random exploration never passed 5 km/h";
}

TEST_F(ExperimentRun, DrawsEveryPlotWhenGnuplotIsInstalled) {
  ASSERT_EQ(outcome().status, 0) << outcome().err;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "no gnuplot";
  EXPECT_GT(fs::file_size(dir() / "plots" / "overview.png"), 1000u);
  EXPECT_GT(fs::file_size(dir() / "plots" / "exploration.png"), 1000u);
  for (double target : kTargets) {
    for (const std::string& controller : kControllers) {
      EXPECT_GT(fs::file_size(dir() / "plots" / (exp::run_name(controller, target) + ".png")),
                1000u);
    }
  }
}

TEST(Experiment, SameSeedGivesTheSameResultsJsonBitForBit) {
  const Scratch scratch("determinism");
  const fs::path& dir = scratch.path();
  const std::string common = "run --no-plots --epochs " + std::to_string(kFewEpochs);
  ASSERT_EQ(run(common + " --seed 11 --out " + (dir / "a").string(), dir).status, 0);
  ASSERT_EQ(run(common + " --seed 11 --out " + (dir / "b").string(), dir).status, 0);
  ASSERT_EQ(run(common + " --seed 12 --out " + (dir / "c").string(), dir).status, 0);
  const std::string a = slurp((dir / "a" / "results.json").string());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, slurp((dir / "b" / "results.json").string()));
  EXPECT_EQ(slurp((dir / "a" / "exploration.csv").string()),
            slurp((dir / "b" / "exploration.csv").string()));
  // A different seed explores differently (so the equality above is not vacuous).
  EXPECT_NE(slurp((dir / "a" / "exploration.csv").string()),
            slurp((dir / "c" / "exploration.csv").string()));
}

TEST(Experiment, BadSetKeyFailsNamingIt) {
  const Scratch scratch("bad_set");
  const fs::path& dir = scratch.path();
  const Outcome o = run("run --set coms.inertial=2 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("coms.inertial"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "results.json"));
}

TEST(Experiment, BadSetValueFailsNamingIt) {
  const Scratch scratch("bad_value");
  const fs::path& dir = scratch.path();
  const Outcome o = run("run --set coms.inertia=-1 --out " + (dir / "out").string(), dir);
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("coms.inertia"), std::string::npos) << o.err;
}

TEST(Experiment, UnknownOptionIsAUsageError) {
  const Scratch scratch("usage");
  const fs::path& dir = scratch.path();
  const Outcome o = run("run --sead 3", dir);
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--sead"), std::string::npos) << o.err;
}

TEST(Experiment, SetOverridesThePlant) {
  const Scratch scratch("set");
  const fs::path& dir = scratch.path();
  const std::string common = "run --no-plots --epochs 1 --seed 5";
  ASSERT_EQ(run(common + " --out " + (dir / "a").string(), dir).status, 0);
  ASSERT_EQ(run(common + " --set coms.inertia=1.8 --out " + (dir / "b").string(), dir).status, 0);
  EXPECT_NE(slurp((dir / "a" / "pid1_5kmh.csv").string()),
            slurp((dir / "b" / "pid1_5kmh.csv").string()));
}

TEST(Experiment, ScheduledExplorationFollowsTheScheduleAndStoresItsCoverage) {
  const Scratch scratch("scheduled");
  const fs::path& dir = scratch.path();
  std::string config = slurp(DDC_CONFIG_DIR "/experiment.yaml");
  const std::string paper_mode = "      mode: random\n";
  ASSERT_NE(config.find(paper_mode), std::string::npos) << "the shipped default is the paper's rule";
  config.replace(config.find(paper_mode), paper_mode.size(), "      mode: scheduled\n");
  const std::string config_path = (dir / "experiment.yaml").string();
  std::ofstream(config_path) << config;
  const std::string common = "run --no-plots --epochs 1 --seed 3";
  const Outcome o = run(common + " --config " + config_path + " --out " + (dir / "s").string(), dir);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("scheduled targets"), std::string::npos) << o.err;
  // The stream records the schedule's targets: standstill and several levels, not one target.
  const auto rows = ddc::ddcnet::read_stream_csv((dir / "s" / "exploration.csv").string());
  ASSERT_EQ(rows.size(), kExplorationRows);
  std::set<double> targets;
  for (const auto& row : rows) targets.insert(row.target_kmh);
  EXPECT_TRUE(targets.count(0.0)) << "the schedule rests at 0";
  EXPECT_GE(targets.size(), 3u);
  // Coverage is stored beside the dataset, with every window counted once.
  const YAML::Node coverage = YAML::LoadFile((dir / "s" / "exploration_coverage.yaml").string());
  EXPECT_EQ(coverage["exploration_mode"].as<std::string>(), "scheduled");
  EXPECT_EQ(coverage["rows"].as<long>(), static_cast<long>(kExplorationRows));
  long windows = coverage["window_speed_kmh"]["below"].as<long>() + coverage["window_speed_kmh"]["above"].as<long>();
  for (const auto& c : coverage["window_speed_kmh"]["counts"]) windows += c.as<long>();
  EXPECT_EQ(windows, coverage["windows"].as<long>());
  // The paper's rule is still the default and writes its own coverage.
  const Outcome paper = run(common + " --out " + (dir / "p").string(), dir);
  ASSERT_EQ(paper.status, 0) << paper.err;
  EXPECT_EQ(YAML::LoadFile((dir / "p" / "exploration_coverage.yaml").string())["exploration_mode"].as<std::string>(),
            "random");
  EXPECT_NE(slurp((dir / "s" / "exploration.csv").string()), slurp((dir / "p" / "exploration.csv").string()));
}

TEST(Experiment, OverlayReplacesProtocolAndControllerKeysAndRejectsUnknownOnes) {
  const Scratch scratch("overlay");
  const fs::path& dir = scratch.path();
  const std::string common = "run --no-plots --epochs 1 --seed 2";
  const Outcome best = run(common + " --overlay " DDC_CONFIG_DIR "/ddc_best.yaml --out " + (dir / "b").string(), dir);
  ASSERT_EQ(best.status, 0) << best.err;
  EXPECT_EQ(YAML::LoadFile((dir / "b" / "exploration_coverage.yaml").string())["exploration_mode"].as<std::string>(),
            "scheduled")
      << "the overlay's ddc_experiment entries apply";
  const auto model = ddc::ddcnet::load_model((dir / "b" / "model.ddcnet").string());
  EXPECT_EQ(model.shape().state_layout.past_commands, 5) << "K from the overlay";
  EXPECT_EQ(model.shape().output_mode, ddc::ddcnet::OutputMode::kDelta);

  const std::string bad = (dir / "bad.yaml").string();
  std::ofstream(bad) << "controller:\n  ros__parameters:\n    ddc:\n      offset_corection: true\n";
  const Outcome o = run(common + " --overlay " + bad + " --out " + (dir / "x").string(), dir);
  EXPECT_NE(o.status, 0);
  EXPECT_NE(o.err.find(bad), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("ddc.offset_corection"), std::string::npos) << o.err;
}

TEST(Experiment, AnEnsembleTrainsItsMembersAndDrivesWithTheirMean) {
  const Scratch scratch("ensemble");
  const fs::path& dir = scratch.path();
  const std::string overlay = (dir / "ensemble.yaml").string();
  std::ofstream(overlay) << "ddc_experiment:\n  ros__parameters:\n    training:\n      ensemble_members: 2\n";
  const std::string common = "run --no-plots --epochs 2 --seed 4";
  const Outcome two = run(common + " --overlay " + overlay + " --out " + (dir / "e").string(), dir);
  ASSERT_EQ(two.status, 0) << two.err;
  EXPECT_NE(two.err.find("ensemble member 1"), std::string::npos) << two.err;
  const auto member0 = ddc::ddcnet::load_model((dir / "e" / "model.ddcnet").string());
  const auto member1 = ddc::ddcnet::load_model((dir / "e" / "model_member1.ddcnet").string());
  EXPECT_NE(member0.metadata().seed, member1.metadata().seed) << "members differ by seed";
  // The single-network run has the same member 0 but drives differently with the mean.
  const Outcome one = run(common + " --out " + (dir / "s").string(), dir);
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_EQ(slurp((dir / "s" / "model.ddcnet").string()), slurp((dir / "e" / "model.ddcnet").string()));
  EXPECT_FALSE(fs::exists(dir / "s" / "model_member1.ddcnet"));
  EXPECT_EQ(slurp((dir / "s" / "pid1_5kmh.csv").string()), slurp((dir / "e" / "pid1_5kmh.csv").string()));
  EXPECT_NE(slurp((dir / "s" / "ddc_5kmh.csv").string()), slurp((dir / "e" / "ddc_5kmh.csv").string()));
}

TEST(Experiment, AStructuredModelWithATrustGateIsSavedComparedAndReported) {
  // Issue 12: training.arx saves the ARX part in the model file (version 2) and compares the
  // network alone, the ARX part and both on held-out windows; the gate's state is recorded.
  const Scratch scratch("structured");
  const fs::path& dir = scratch.path();
  const std::string overlay = (dir / "structured.yaml").string();
  std::ofstream(overlay) << "ddc_experiment:\n  ros__parameters:\n    training:\n      arx: true\n"
                            "      ensemble_members: 2\ncontroller:\n  ros__parameters:\n    ddc:\n"
                            "      trust:\n        enabled: true\n";
  const Outcome out = run("run --no-plots --epochs 2 --seed 4 --overlay " + overlay + " --out " +
                              (dir / "a").string(), dir);
  ASSERT_EQ(out.status, 0) << out.err;
  EXPECT_NE(out.err.find("ARX part"), std::string::npos) << out.err;
  const ddc::ddcnet::Ensemble model = ddc::ddcnet::load_ensemble((dir / "a" / "model.ddcnet").string());
  ASSERT_TRUE(model.linear().has_value());
  EXPECT_EQ(model.size(), 2);
  const std::string comparison = slurp((dir / "a" / "model_comparison.csv").string());
  for (const char* m : {"\nnet,all,", "\narx,all,", "\narx+net,all,"}) {
    EXPECT_NE(comparison.find(m), std::string::npos) << m;
  }
  EXPECT_NE(slurp((dir / "a" / "results.json").string()).find("\"trust_closed_fraction\": "), std::string::npos);
  EXPECT_NE(slurp((dir / "a" / "ddc_5kmh_solutions.csv").string()).find(",trust_closed,fallback_weight,"),
            std::string::npos);
}

TEST(Experiment, ActiveAcquisitionSpendsTheBudgetsLastPartNearTheTargetsAndReportsCoverageBeforeAndAfter) {
  // Issue 12 item 3: the same 60 s; the first 40 s scheduled, a model of them, then dwells at
  // the levels near run.targets_kmh where it disagrees most; the stream's targets say so.
  const Scratch scratch("active");
  const fs::path& dir = scratch.path();
  const std::string common = "run --no-plots --epochs 2 --seed 5";
  const Outcome o = run(common + " --overlay " DDC_CONFIG_DIR "/robust/active.yaml --out " + (dir / "a").string(), dir);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("active exploration: model of the first 40.0 s"), std::string::npos) << o.err;
  const YAML::Node active = YAML::LoadFile((dir / "a" / "exploration_active.yaml").string());
  EXPECT_DOUBLE_EQ(active["switch_s"].as<double>(), 40.0);
  ASSERT_EQ(active["candidates"].size(), 10u);  // 5 levels within +-20 % of 5 and of 10 km/h
  ASSERT_EQ(active["dwells"].size(), 4u);       // 20 s in dwells of 5 s
  std::set<double> candidates;
  for (const auto& c : active["candidates"]) {
    const double level = c["level_kmh"].as<double>();
    EXPECT_TRUE((level >= 4.0 - 1e-9 && level <= 6.0 + 1e-9) || (level >= 8.0 - 1e-9 && level <= 12.0 + 1e-9)) << level;
    EXPECT_GE(c["spread_kmh"].as<double>(), 0.0);
    candidates.insert(level);
  }
  const auto rows = ddc::ddcnet::read_stream_csv((dir / "a" / "exploration.csv").string());
  ASSERT_EQ(rows.size(), kExplorationRows);
  for (const auto& row : rows) {
    if (row.time_s < 40.0 - 1e-9) continue;
    EXPECT_TRUE(candidates.count(row.target_kmh)) << "t = " << row.time_s << ": target " << row.target_kmh;
  }
  // Before: the first part's 200 rows; after: all 300.
  const YAML::Node before = YAML::LoadFile((dir / "a" / "exploration_coverage_before_active.yaml").string());
  const YAML::Node after = YAML::LoadFile((dir / "a" / "exploration_coverage.yaml").string());
  EXPECT_EQ(before["rows"].as<long>(), 200);
  EXPECT_EQ(after["rows"].as<long>(), static_cast<long>(kExplorationRows));
  EXPECT_EQ(after["exploration_mode"].as<std::string>(), "scheduled + active");
  // The first 40 s are the scheduled exploration's: the same rows as without the active part.
  const Outcome plain = run(common + " --overlay " DDC_CONFIG_DIR "/ddc_best.yaml --out " + (dir / "p").string(), dir);
  ASSERT_EQ(plain.status, 0) << plain.err;
  const auto plain_rows = ddc::ddcnet::read_stream_csv((dir / "p" / "exploration.csv").string());
  ASSERT_EQ(plain_rows.size(), rows.size());
  std::size_t same = 0;
  while (same < rows.size() && rows[same].command_deg == plain_rows[same].command_deg) ++same;
  // (The schedule is the same one, cut at 40 s instead of 60 s.)
  EXPECT_GE(same, 200u) << "the first part differs from the scheduled exploration at row " << same;
  EXPECT_LT(same, rows.size()) << "the active part changed nothing";
  // Refused where it cannot work, naming the keys.
  const std::string one = (dir / "one.yaml").string();
  std::ofstream(one) << "ddc_experiment:\n  ros__parameters:\n    exploration:\n      mode: scheduled\n"
                        "      active:\n        enabled: true\n";
  const Outcome refused = run(common + " --overlay " + one + " --out " + (dir / "x").string(), dir);
  EXPECT_NE(refused.status, 0);
  EXPECT_NE(refused.err.find("training.ensemble_members = 1"), std::string::npos) << refused.err;
}

TEST(Family, BarTableCountsThePlantsWhereTheWorstSeedMeetsTheBar) {
  // Hand-made rows: plant "a" meets the bar (worst 3 s ≤ min(PID1 4 s, 1.2 × 3 s) at both
  // cells, 5 % overshoot); plant "b" misses it (one seed never converges at 10 km/h).
  exp::FamilyResult result;
  result.band_fractions = {0.2, 0.1};
  const auto row = [&](const std::string& plant, const std::string& config, std::uint64_t seed, double target,
                       std::optional<double> t20, std::optional<double> t10, double overshoot,
                       std::optional<double> gate = std::nullopt) {
    exp::RunMetrics m;
    m.controller = config.substr(0, config.find('_'));
    m.target_kmh = target;
    m.t_conv_s = {t20, t10};
    m.overshoot_pct = overshoot;
    m.trust_closed_fraction = gate;
    result.rows.push_back({plant, config, seed, m});
  };
  for (const std::string plant : {"a", "b"}) {
    for (std::uint64_t seed : {1, 2}) {
      row(plant, "pid1_nominal", seed, 5, 4.0, 4.5, 5);
      row(plant, "pid1_nominal", seed, 10, 4.0, 4.0, 5);
      row(plant, "pid1_retuned", seed, 5, 3.0, 3.5, 5);
      row(plant, "pid1_retuned", seed, 10, 3.0, 3.0, 5);
    }
  }
  row("a", "ddc_x", 1, 5, 2.5, 3.0, 5, 0.1);
  row("a", "ddc_x", 1, 10, 3.0, 3.0, 4, 0.3);
  row("a", "ddc_x", 2, 5, 3.0, 3.0, 5, 0.0);
  row("a", "ddc_x", 2, 10, 3.0, 3.5, 5, 0.0);
  row("b", "ddc_x", 1, 5, 2.5, 3.0, 5, 0.0);
  row("b", "ddc_x", 1, 10, 3.0, std::nullopt, 5, 0.0);
  row("b", "ddc_x", 2, 5, 3.0, 25.0, 5, 0.0);
  row("b", "ddc_x", 2, 10, 3.0, 3.0, 5, 0.0);
  const std::string table = exp::family_bar_table(result, {5.0, 10.0});
  EXPECT_NE(table.find("| a | ddc_x | 2.75 / 3.00 (3.60) | 3.25 / 3.50 (3.60) | 5.0 % | 0 | 10.0 % | yes |"),
            std::string::npos) << table;
  EXPECT_NE(table.find("| b | ddc_x | 2.75 / 3.00 (3.60) | never / never (3.60) | 5.0 % | 1 | 0.0 % | no |"),
            std::string::npos) << table;
  EXPECT_NE(table.find("- ddc_x: bar met on 1 of 2 plants; 1 runs over 20 s or never"), std::string::npos) << table;
  // Without PID rows there is no bar to report.
  exp::FamilyResult ddc_only = result;
  std::erase_if(ddc_only.rows, [](const exp::FamilyRow& r) { return !r.config.starts_with("ddc_"); });
  EXPECT_EQ(exp::family_bar_table(ddc_only, {5.0, 10.0}), "");
}

TEST(Family, RunsEveryPlantSeedAndConfigWithRowsThatMatchASingleRun) {
  const Scratch scratch("family");
  const fs::path& dir = scratch.path();
  // A small protocol so the test is quick: 2 epochs, a 2-point grid and no refinement.
  std::string config = slurp(DDC_CONFIG_DIR "/experiment.yaml");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"epochs: 100", "epochs: 2"}, {"grid_points: 5", "grid_points: 2"}, {"refine_rounds: 4", "refine_rounds: 0"}}) {
    ASSERT_NE(config.find(from), std::string::npos) << from;
    config.replace(config.find(from), from.size(), to);
  }
  const std::string experiment = (dir / "experiment.yaml").string();
  std::ofstream(experiment) << config;
  const std::string family = (dir / "family.yaml").string();
  std::ofstream(family) << "plants:\n  nominal: " DDC_CONFIG_DIR "/plant.yaml\n  heavy: " DDC_CONFIG_DIR
                           "/plants/heavy.yaml\nseeds: [2]\ntable: " DDC_CONFIG_DIR
                           "/joint_muscle_table.yaml\ncontroller: " DDC_CONFIG_DIR "/controller.yaml\nexperiment: "
                        << experiment << "\nddc_configs:\n  paper:\n    experiment: " << experiment
                        << "\n    controller: " DDC_CONFIG_DIR "/controller.yaml\n";
  const Outcome o = run("family --family " + family + " --out " + (dir / "f").string(), dir);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("| heavy | pid1_retuned |"), std::string::npos) << o.out;
  EXPECT_NE(o.err.find("tune-pid"), std::string::npos) << o.err;
  // The family figure's data: a header with the 5 configurations, one line per plant.
  const std::string bars = slurp((dir / "f" / "plots" / "family_5kmh_20.csv").string());
  EXPECT_EQ(bars.rfind("plant,pid1_nominal,pid2_nominal,pid1_retuned,pid2_retuned,ddc_paper\nnominal,", 0), 0u) << bars;
  EXPECT_NE(bars.find("\nheavy,"), std::string::npos) << bars;
  EXPECT_TRUE(fs::exists(dir / "f" / "plots" / "family.gp"));
  EXPECT_TRUE(fs::exists(dir / "f" / "plots" / "family.png")) << o.out;  // gnuplot: scripts/setup.sh

  const YAML::Node runs = YAML::LoadFile((dir / "f" / "results.json").string())["runs"];
  // 2 plants x 1 seed x (4 PID configs + 1 DDC config) x 2 targets.
  ASSERT_EQ(runs.size(), 2u * 5u * kTargets.size());
  std::set<std::string> configs;
  for (const auto& r : runs) {
    configs.insert(r["config"].as<std::string>());
    EXPECT_EQ(r["seed"].as<int>(), 2);
  }
  EXPECT_EQ(configs, (std::set<std::string>{"pid1_nominal", "pid2_nominal", "pid1_retuned", "pid2_retuned", "ddc_paper"}));

  // The nominal rows are exactly what `run` reports for the same plant, seed and protocol.
  const Outcome single = run("run --no-plots --seed 2 --config " + experiment + " --out " + (dir / "r").string(), dir);
  ASSERT_EQ(single.status, 0) << single.err;
  const YAML::Node reference = YAML::LoadFile((dir / "r" / "results.json").string())["runs"];
  std::size_t compared = 0;
  for (const auto& r : runs) {
    if (r["plant"].as<std::string>() != "nominal") continue;
    const std::string cfg = r["config"].as<std::string>();
    const std::string controller = cfg == "ddc_paper" ? "ddc" : cfg.substr(0, 4);
    if (cfg.ends_with("_retuned")) continue;
    for (const auto& ref : reference) {
      if (ref["controller"].as<std::string>() == controller && ref["target_kmh"].as<double>() == r["target_kmh"].as<double>()) {
        EXPECT_EQ(YAML::Dump(ref["t_conv_20_s"]), YAML::Dump(r["t_conv_20_s"])) << cfg;
        EXPECT_EQ(ref["command_tv_deg"].as<double>(), r["command_tv_deg"].as<double>()) << cfg;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 3u * kTargets.size());
}

TEST(Family, PlotDataIsTheWorstOfTheSeedsWithNeverAtTheRunLength) {
  using ddc::experiment::FamilyResult;
  using ddc::experiment::RunMetrics;
  FamilyResult result;
  result.band_fractions = {0.2, 0.1};
  const auto row = [&](const std::string& plant, const std::string& config, std::uint64_t seed,
                       double target, std::optional<double> t20, double overshoot) {
    RunMetrics m{config.substr(0, 4), target, {t20, std::nullopt}, overshoot, std::nullopt, 0.0, std::nullopt};
    result.rows.push_back({plant, config, seed, m});
  };
  row("nominal", "pid1_nominal", 1, 5, 3.0, 4.0);
  row("nominal", "pid1_nominal", 2, 5, 3.5, 12.0);   // worst seed at 5 km/h
  row("nominal", "pid1_nominal", 1, 10, 9.0, 1.0);   // another target: not in the 5 km/h panel
  row("nominal", "ddc_best", 1, 5, std::nullopt, 2.0);  // never -> the run length
  row("heavy", "pid1_nominal", 1, 5, 7.25, 30.0);
  EXPECT_EQ(ddc::experiment::family_plot_data(result, 5, 0, 40.0),
            "plant,pid1_nominal,ddc_best\nnominal,3.5,40\nheavy,7.25,?\n");
  EXPECT_EQ(ddc::experiment::family_plot_data(result, 5, std::nullopt, 40.0),
            "plant,pid1_nominal,ddc_best\nnominal,12,2\nheavy,30,?\n");
}

TEST(Family, BadFamilyFileNamesTheFileAndEntry) {
  const Scratch scratch("family_bad");
  const fs::path& dir = scratch.path();
  const std::string family = (dir / "family.yaml").string();
  std::ofstream(family) << "plants: {}\nseeds: [1]\n";
  const Outcome o = run("family --family " + family + " --out " + (dir / "f").string(), dir);
  EXPECT_NE(o.status, 0);
  EXPECT_NE(o.err.find(family), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("plants"), std::string::npos) << o.err;
}

// --- Sweeps: --jobs, --shard and merge (issue 18) ---

/// Every regular file under @p root by relative path, except the gnuplot scripts, whose `cd`
/// line names their own folder.
std::map<std::string, std::string> tree_bytes(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() == ".gp") continue;
    files[fs::relative(entry.path(), root).string()] = slurp(entry.path().string());
  }
  return files;
}

/// Names of the files whose bytes differ or that only one tree has.
std::vector<std::string> tree_differences(const fs::path& a, const fs::path& b) {
  const auto x = tree_bytes(a), y = tree_bytes(b);
  std::vector<std::string> differ;
  for (const auto& [name, bytes] : x) {
    const auto it = y.find(name);
    if (it == y.end() || it->second != bytes) differ.push_back(name);
  }
  for (const auto& [name, bytes] : y) {
    if (!x.count(name)) differ.push_back(name + " (only in " + b.string() + ")");
  }
  return differ;
}

constexpr int kSweepGroups = 10;  // 2 tune-pid + 2 plants x 2 seeds x (1 DDC + 1 nominal PID)
constexpr std::size_t kSweepRows = 2 * 2 * 5 * 2;  // plants x seeds x configs x targets

/// A family of 2 plants x 2 seeds with one DDC configuration on a short protocol (20 s of
/// exploration, 10 s runs, 2 epochs, a 2-point tune grid with 1 refinement round), so a whole
/// family takes seconds.
std::string write_sweep_family(const fs::path& dir, const std::string& name, const std::string& seeds,
                               const std::string& extra = "") {
  const std::string experiment = (dir / "sweep_experiment.yaml").string();
  std::ofstream(experiment) << "ddc_experiment:\n  ros__parameters:\n    exploration:\n      duration_s: 20.0\n"
                               "    run:\n      duration_s: 10.0\n    training:\n      epochs: 2\n"
                               "    tune:\n      grid_points: 2\n      refine_rounds: 1\n"
                               "      noise_realisations: 1\n      oscillation_window_s: 5.0\n";
  const std::string family = (dir / name).string();
  std::ofstream(family) << "plants:\n  nominal: " DDC_CONFIG_DIR "/plant.yaml\n  heavy: " DDC_CONFIG_DIR
                           "/plants/heavy.yaml\nseeds: " << seeds << "\ntable: " DDC_CONFIG_DIR
                           "/joint_muscle_table.yaml\ncontroller: " DDC_CONFIG_DIR "/controller.yaml\nexperiment: "
                        << experiment << "\nddc_configs:\n  paper:\n    experiment: " << experiment
                        << "\n    controller: " DDC_CONFIG_DIR "/controller.yaml\n" << extra;
  return family;
}

/// The sweep family run whole with --jobs 1 ("j1") and --jobs 3 ("j3"), as shards 1/2 ("s1")
/// and 2/2 ("s2"), and those merged ("m"): each made on first use, so a test (its own process
/// under ctest) runs only what it reads.
class Sweep : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new Scratch("sweep");
    family_ = new std::string(write_sweep_family(dir(), "family.yaml", "[2, 3]"));
    outcomes_ = new std::map<std::string, Outcome>;
  }
  static void TearDownTestSuite() {
    delete outcomes_;
    delete family_;
    delete scratch_;
  }
  static const fs::path& dir() { return scratch_->path(); }
  static const Outcome& outcome(const std::string& name) {
    if (const auto it = outcomes_->find(name); it != outcomes_->end()) return it->second;
    const std::string family = "family --family " + *family_ + " --out " + (dir() / name).string();
    std::string args;
    if (name == "j1") args = family + " --jobs 1";
    if (name == "j3") args = family + " --jobs 3";
    if (name == "s1") args = family + " --jobs 2 --shard 1/2";
    if (name == "s2") args = family + " --jobs 1 --shard 2/2";
    if (name == "m") {
      outcome("s1");
      outcome("s2");
      args = "merge " + (dir() / "s1").string() + " " + (dir() / "s2").string() + " --out " + (dir() / "m").string();
    }
    return outcomes_->emplace(name, run(args, dir())).first->second;
  }

 private:
  static Scratch* scratch_;
  static std::string* family_;
  static std::map<std::string, Outcome>* outcomes_;
};
Scratch* Sweep::scratch_ = nullptr;
std::string* Sweep::family_ = nullptr;
std::map<std::string, Outcome>* Sweep::outcomes_ = nullptr;

TEST_F(Sweep, OneAndThreeJobsWriteTheSameBytes) {
  ASSERT_EQ(outcome("j1").status, 0) << outcome("j1").err;
  ASSERT_EQ(outcome("j3").status, 0) << outcome("j3").err;
  EXPECT_EQ(tree_differences(dir() / "j1", dir() / "j3"), std::vector<std::string>{});
  EXPECT_TRUE(fs::exists(dir() / "j3" / "plots" / "family_5kmh_20.csv"));
  EXPECT_TRUE(fs::exists(dir() / "j3" / "tuned_gains_heavy.yaml"));
  EXPECT_TRUE(fs::exists(dir() / "j3" / "heavy" / "paper_seed3" / "model.ddcnet"));
}

TEST_F(Sweep, RowsAreOrderedByPlantConfigSeedAndTarget) {
  ASSERT_EQ(outcome("j3").status, 0) << outcome("j3").err;
  const YAML::Node runs = YAML::LoadFile((dir() / "j3" / "results.json").string())["runs"];
  ASSERT_EQ(runs.size(), kSweepRows);
  const std::vector<std::string> plants = {"nominal", "heavy"};
  const std::vector<std::string> configs = {"pid1_nominal", "pid2_nominal", "pid1_retuned", "pid2_retuned", "ddc_paper"};
  std::size_t i = 0;
  for (const std::string& plant : plants) {
    for (const std::string& config : configs) {
      for (const int seed : {2, 3}) {
        for (const double target : kTargets) {
          const YAML::Node r = runs[i++];
          EXPECT_EQ(r["plant"].as<std::string>(), plant) << "row " << i;
          EXPECT_EQ(r["config"].as<std::string>(), config) << "row " << i;
          EXPECT_EQ(r["seed"].as<int>(), seed) << "row " << i;
          EXPECT_EQ(r["target_kmh"].as<double>(), target) << "row " << i;
        }
      }
    }
  }
}

TEST_F(Sweep, ReportsOneProgressLinePerGroupWithRunsAndEta) {
  const Outcome& three = outcome("j3");
  ASSERT_EQ(three.status, 0) << three.err;
  const std::regex line(R"(family: [^\n]+; groups (\d+)/(\d+), runs (\d+)/(\d+), [^\n]+ elapsed, ETA [^\n]+)");
  std::set<int> groups;
  int last_runs = 0;
  for (auto it = std::sregex_iterator(three.err.begin(), three.err.end(), line); it != std::sregex_iterator(); ++it) {
    groups.insert(std::stoi((*it)[1]));
    EXPECT_EQ(std::stoi((*it)[2]), kSweepGroups);
    EXPECT_GT(std::stoi((*it)[3]), last_runs) << it->str();
    EXPECT_LE(std::stoi((*it)[3]), std::stoi((*it)[4])) << it->str();
    last_runs = std::stoi((*it)[3]);
  }
  EXPECT_EQ(groups.size(), static_cast<std::size_t>(kSweepGroups)) << three.err;
  EXPECT_EQ(*groups.rbegin(), kSweepGroups) << three.err;
}

TEST_F(Sweep, ShardsAreDisjointAndMergeIntoTheSameBytesAsTheWholeFamily) {
  for (const char* name : {"j1", "s1", "s2", "m"}) ASSERT_EQ(outcome(name).status, 0) << name << outcome(name).err;
  const YAML::Node a = YAML::LoadFile((dir() / "s1" / "shard.json").string());
  const YAML::Node b = YAML::LoadFile((dir() / "s2" / "shard.json").string());
  EXPECT_EQ(a["rows"].size() + b["rows"].size(), kSweepRows);
  EXPECT_GT(a["rows"].size(), 0u);
  EXPECT_GT(b["rows"].size(), 0u);
  std::set<int> groups;
  for (const auto& g : a["groups"]) groups.insert(g.as<int>());
  for (const auto& g : b["groups"]) EXPECT_TRUE(groups.insert(g.as<int>()).second) << "group " << g << " in both";
  EXPECT_EQ(groups.size(), static_cast<std::size_t>(kSweepGroups));
  EXPECT_FALSE(fs::exists(dir() / "s1" / "results.json")) << "a shard is not the family";
  EXPECT_EQ(tree_differences(dir() / "j1", dir() / "m"), std::vector<std::string>{});
  EXPECT_EQ(slurp((dir() / "m" / "results.json").string()), slurp((dir() / "j1" / "results.json").string()));
  EXPECT_NE(outcome("m").out.find("| heavy | pid2_retuned |"), std::string::npos) << outcome("m").out;
}

TEST_F(Sweep, MergeRefusesAShardOfADifferentFamilyFile) {
  ASSERT_EQ(outcome("s1").status, 0) << outcome("s1").err;
  // The same sweep but for one comment: its results would agree, its family file does not.
  const std::string other = write_sweep_family(dir(), "other_family.yaml", "[2, 3]", "# edited\n");
  const Outcome o2 = run("family --family " + other + " --out " + (dir() / "o2").string() + " --shard 2/2", dir());
  ASSERT_EQ(o2.status, 0) << o2.err;
  const Outcome m = run("merge " + (dir() / "s1").string() + " " + (dir() / "o2").string() + " --out " +
                            (dir() / "mo").string(), dir());
  EXPECT_NE(m.status, 0);
  EXPECT_NE(m.err.find((dir() / "o2").string() + ": a different family file"), std::string::npos) << m.err;
  EXPECT_NE(m.err.find("other_family.yaml"), std::string::npos) << m.err;
  EXPECT_FALSE(fs::exists(dir() / "mo" / "results.json"));
}

TEST_F(Sweep, MergeRefusesAShardOfOtherSeeds) {
  ASSERT_EQ(outcome("s1").status, 0) << outcome("s1").err;
  const std::string other = write_sweep_family(dir(), "seeds_family.yaml", "[2, 4]");
  const Outcome o2 = run("family --family " + other + " --out " + (dir() / "x2").string() + " --shard 2/2", dir());
  ASSERT_EQ(o2.status, 0) << o2.err;
  const Outcome m = run("merge " + (dir() / "s1").string() + " " + (dir() / "x2").string() + " --out " +
                            (dir() / "mx").string(), dir());
  EXPECT_NE(m.status, 0);
  EXPECT_NE(m.err.find((dir() / "x2").string() + ": seeds"), std::string::npos) << m.err;
  EXPECT_NE(m.err.find("differ from"), std::string::npos) << m.err;
  EXPECT_FALSE(fs::exists(dir() / "mx" / "results.json"));
}

TEST_F(Sweep, MergeRefusesAMissingOrRepeatedShard) {
  ASSERT_EQ(outcome("s1").status, 0) << outcome("s1").err;
  const std::string s1 = (dir() / "s1").string();
  const Outcome missing = run("merge " + s1 + " --out " + (dir() / "mm").string(), dir());
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.err.find("shard 2/2 missing"), std::string::npos) << missing.err;
  const Outcome twice = run("merge " + s1 + " " + s1 + " --out " + (dir() / "mm").string(), dir());
  EXPECT_NE(twice.status, 0);
  EXPECT_NE(twice.err.find("shard 1/2 is already given as " + s1), std::string::npos) << twice.err;
  const Outcome whole = run("merge " + (dir() / "j1").string() + " --out " + (dir() / "mm").string(), dir());
  EXPECT_NE(whole.status, 0);
  EXPECT_NE(whole.err.find("no shard.json"), std::string::npos) << whole.err;
}

TEST(TunePid, OneAndThreeJobsFindTheSameGains) {
  const Scratch scratch("tune_jobs");
  const fs::path& dir = scratch.path();
  std::ofstream(dir / "experiment.yaml")
      << "ddc_experiment:\n  ros__parameters:\n    run:\n      duration_s: 10.0\n"
         "    tune:\n      grid_points: 2\n      refine_rounds: 2\n      noise_realisations: 1\n"
         "      oscillation_window_s: 5.0\n";
  const std::string common = "tune-pid --config " + (dir / "experiment.yaml").string() + " --out ";
  const Outcome one = run(common + (dir / "j1").string() + " --jobs 1", dir);
  ASSERT_EQ(one.status, 0) << one.err;
  const Outcome three = run(common + (dir / "j3").string() + " --jobs 3", dir);
  ASSERT_EQ(three.status, 0) << three.err;
  EXPECT_EQ(slurp((dir / "j1" / "tuned_gains.yaml").string()), slurp((dir / "j3" / "tuned_gains.yaml").string()));
  // The search's report (gain sets, rejections, runs, best gains and cost) up to the path line.
  const auto report = [](const std::string& out) { return out.substr(0, out.find("tuned gains")); };
  EXPECT_EQ(report(one.out), report(three.out));
  // One progress line per grid and refinement round of each controller, with an ETA.
  const std::regex line(R"(tune: pid[12] (grid|refinement round)[^\n]+; groups \d+/6, runs \d+/\d+, [^\n]+ETA)");
  EXPECT_EQ(std::distance(std::sregex_iterator(three.err.begin(), three.err.end(), line), std::sregex_iterator()), 6)
      << three.err;
}

TEST(SweepUsage, JobsAndShardAreRefusedWhereTheyDoNothing) {
  const Scratch scratch("sweep_usage");
  EXPECT_EQ(run("run --jobs 2", scratch.path()).status, 2);
  EXPECT_EQ(run("tune-pid --shard 1/2", scratch.path()).status, 2);
  EXPECT_EQ(run("family --shard 3/2", scratch.path()).status, 2);
  EXPECT_EQ(run("family --jobs 0", scratch.path()).status, 2);
}

TEST(ParallelFor, RunsEveryIndexOnceAndRethrowsTheLowestFailure) {
  std::vector<std::atomic<int>> calls(50);
  exp::parallel_for(calls.size(), 3, [&](std::size_t i) { ++calls[i]; });
  for (const auto& c : calls) EXPECT_EQ(c.load(), 1);
  try {
    exp::parallel_for(calls.size(), 3, [](std::size_t i) {
      if (i == 7 || i == 30) throw std::runtime_error("task " + std::to_string(i));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 7");
  }
}

TEST(MakeTable, OutputLoadsAndMatchesTheNominalGeometry) {
  const Scratch scratch("make_table");
  const fs::path& dir = scratch.path();
  const std::string table_path = (dir / "table.yaml").string();
  const Outcome o = run("make-table --out " + table_path, dir);
  ASSERT_EQ(o.status, 0) << o.err;
  const auto table = ddc::muscle::JointMuscleTable::load(table_path);
  const ddc::plant::PlantParams params =
      ddc::plant::load_plant_params(DDC_CONFIG_DIR "/plant.yaml");
  EXPECT_EQ(table.min_angle_deg(), params.ankle.limit_min_deg);
  EXPECT_EQ(table.max_angle_deg(), params.ankle.limit_max_deg);
  ASSERT_GE(table.angles_deg().size(), 20u);
  for (std::size_t row = 0; row < table.angles_deg().size(); ++row) {
    const double angle = table.angles_deg()[row];
    for (int m = 0; m < ddc::plant::kMuscleCount; ++m) {
      EXPECT_EQ(table.row_lengths_m(row)[static_cast<std::size_t>(m)],
                ddc::plant::nominal_path_length_m(params, m, angle))
          << "row " << row << " muscle " << m;
    }
  }
}

TEST(MakeTable, ShippedTableIsTheNominalPlantsTable) {
  const auto shipped = ddc::muscle::JointMuscleTable::load(DDC_CONFIG_DIR "/joint_muscle_table.yaml");
  const auto built = exp::make_joint_muscle_table(
      ddc::plant::load_plant_params(DDC_CONFIG_DIR "/plant.yaml"));
  ASSERT_EQ(shipped.angles_deg().size(), built.angles_deg().size())
      << "regenerate with: ddc_experiment make-table";
  for (std::size_t row = 0; row < built.angles_deg().size(); ++row) {
    EXPECT_EQ(shipped.angles_deg()[row], built.angles_deg()[row]);
    for (std::size_t m = 0; m < built.muscle_count(); ++m) {
      // Within a picometre, not bit for bit: the sanitizer builds' -O1 contracts the geometry's
      // floating point differently (1 ulp), and any real change of the table is far larger.
      EXPECT_NEAR(shipped.row_lengths_m(row)[m], built.row_lengths_m(row)[m], 1e-12)
          << "row " << row << "; regenerate with: ddc_experiment make-table";
    }
  }
}

TEST(TunePid, ReportsRobotTimeAndWritesLoadableGains) {
  const Scratch scratch("tune");
  const fs::path& dir = scratch.path();
  // A small search: 2 grid points per axis, 1 refinement round, 20 s runs, 2 noise realisations.
  std::ofstream(dir / "experiment.yaml")
      << "ddc_experiment:\n  ros__parameters:\n    run:\n      duration_s: 20.0\n"
         "    tune:\n      grid_points: 2\n      refine_rounds: 1\n      noise_realisations: 2\n";
  const Outcome o =
      run("tune-pid --config " + (dir / "experiment.yaml").string() + " --out " + dir.string(), dir);
  ASSERT_EQ(o.status, 0) << o.err;
  // Each controller: a 2 × 2 × 3 grid (kd also 0) + at most 6 refinements, each gain set run
  // at both targets on both noise realisations; robot time = runs × 20 s.
  for (const std::string controller : {"pid1", "pid2"}) {
    const std::regex line(controller +
                          R"(: (\d+) gain sets, \d+ rejected for sustained oscillation, (\d+) runs of 20 s = (\d+) s)");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(o.out, m, line)) << o.out;
    const int sets = std::stoi(m[1]);
    const int runs = std::stoi(m[2]);
    EXPECT_GE(sets, 12);
    EXPECT_LE(sets, 18);
    EXPECT_EQ(runs, 2 * 2 * sets);
    EXPECT_EQ(std::stoi(m[3]), 20 * runs);
  }
  EXPECT_NE(o.out.find("against 60 s of Random exploration"), std::string::npos) << o.out;
  const auto gains = ddc::controller::load_controller_params((dir / "tuned_gains.yaml").string());
  EXPECT_GE(gains.pid1.kp, 0.2);
  EXPECT_LE(gains.pid1.kp, 10.0);
  EXPECT_GE(gains.pid2.t_delay_s, 0.3);
  EXPECT_LE(gains.pid2.t_delay_s, 10.0);
}

TEST(Seeds, TuningRealisationZeroKeepsItsSeedAndOthersDiffer) {
  const ddc::experiment::Seeds seeds(1);
  EXPECT_EQ(seeds.tuning_plant(0), seeds.tuning_plant(0, 0));
  std::set<std::uint64_t> distinct;
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t ti = 0; ti < 2; ++ti) distinct.insert(seeds.tuning_plant(ti, r));
  }
  for (std::size_t ti = 0; ti < 2; ++ti) distinct.insert(seeds.evaluation_plant(ti));
  EXPECT_EQ(distinct.size(), 8u);  // no realisation shares the noise of another or of the evaluation
}

TEST(PlantFile, VariantAppliesItsOverridesToItsBase) {
  const Scratch scratch("variant");
  const fs::path& dir = scratch.path();
  fs::copy_file(DDC_CONFIG_DIR "/plant.yaml", dir / "plant.yaml");
  fs::create_directories(dir / "plants");
  std::ofstream(dir / "plants" / "heavy.yaml")
      << "base: ../plant.yaml\nset: {coms.inertia: 1.8, body_image_error.r_scale: [0.1, 0.0, -0.1]}\n";
  const auto variant = exp::load_plant_file((dir / "plants" / "heavy.yaml").string());
  auto expected = ddc::plant::load_plant_params((dir / "plant.yaml").string());
  ddc::plant::apply_override(expected, "coms.inertia", "1.8");
  ddc::plant::apply_override(expected, "body_image_error.r_scale", "[0.1, 0.0, -0.1]");
  EXPECT_EQ(variant.coms.inertia, 1.8);
  EXPECT_EQ(variant.body_image_error.r_scale, expected.body_image_error.r_scale);
  EXPECT_EQ(variant.coms.delay, expected.coms.delay);
}

TEST(PlantFile, VariantWithAnUnknownKeyFailsNamingFileAndLine) {
  const Scratch scratch("variant_bad");
  const fs::path& dir = scratch.path();
  fs::copy_file(DDC_CONFIG_DIR "/plant.yaml", dir / "plant.yaml");
  std::ofstream(dir / "bad.yaml") << "base: plant.yaml\nset:\n  coms.inertia: 1.8\n  coms.nope: 2\n";
  try {
    exp::load_plant_file((dir / "bad.yaml").string());
    FAIL() << "unknown key accepted";
  } catch (const ddc::plant::PlantConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml:4"), std::string::npos) << what;
    EXPECT_NE(what.find("coms.nope"), std::string::npos) << what;
  }
}

TEST(PlantFile, VariantCycleIsRejected) {
  const Scratch scratch("variant_cycle");
  const fs::path& dir = scratch.path();
  std::ofstream(dir / "a.yaml") << "base: b.yaml\n";
  std::ofstream(dir / "b.yaml") << "base: a.yaml\n";
  EXPECT_THROW(exp::load_plant_file((dir / "a.yaml").string()), ddc::plant::PlantConfigError);
}

TEST(Oscillation, CountsOnlySignChangesThroughTheHysteresisBandInTheWindow) {
  exp::Episode e;
  const exp::OscillationRule rule{10.0, 0.02, 4};
  // 40 s at 50 Hz around 10 km/h: a 4 s-period sine of ±0.5 km/h from t = 28 s, of ±0.1 km/h
  // (inside the ±0.2 km/h band) before.
  for (int i = 0; i <= 2000; ++i) {
    const double t = i * 0.02;
    const double amplitude = t >= 28.0 ? 0.5 : 0.1;
    e.frame_time_s.push_back(t);
    e.frame_speed_kmh.push_back(10.0 + amplitude * std::sin(2.0 * M_PI * t / 4.0));
  }
  // Window [30, 40]: below, above, below, above, below the band → 4 changes.
  EXPECT_EQ(exp::error_sign_changes(e, 10.0, rule), 4);
  // A band wider than the amplitude sees nothing.
  EXPECT_EQ(exp::error_sign_changes(e, 10.0, {10.0, 0.06, 4}), 0);
  // A sensor this noisy (3 × 0.2 km/h rms = ±0.6 km/h) widens the band past the amplitude too.
  EXPECT_EQ(exp::error_sign_changes(e, 10.0, rule, 0.2), 0);
  EXPECT_EQ(exp::error_sign_changes(e, 10.0, rule, 0.05), 4);  // ±0.15 < ±0.2: the 2 % band rules
}

TEST(Results, JsonWritesNullForNeverConverged) {
  exp::ResultsTable table;
  table.band_fractions = {0.2, 0.1};
  table.runs.push_back({"ddc", 10.0, {std::nullopt, std::nullopt}, 0.0, std::nullopt, 12.5, std::nullopt});
  const std::string json = exp::results_json(table);
  EXPECT_NE(json.find("\"t_conv_20_s\": null, \"t_conv_10_s\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"rms_kmh\": null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"command_tv_deg\": 12.5"), std::string::npos) << json;
}

TEST(Experiment, ClosedLoopRefitTriesAndAcceptsAndStillWritesEveryOutput) {
  const Scratch scratch("refit");
  const fs::path& dir = scratch.path();
  std::string config = slurp(DDC_CONFIG_DIR "/experiment.yaml");
  const std::string off = "    refit:\n      enabled: false\n";
  ASSERT_NE(config.find(off), std::string::npos) << "the shipped default is off";
  config.replace(config.find(off), off.size(), "    refit:\n      enabled: true\n");
  const std::string config_path = (dir / "experiment.yaml").string();
  std::ofstream(config_path) << config;
  // 20 epochs: a weak exploration model, which the run's own data improves on.
  const std::string common = "run --no-plots --epochs 20 --seed 3";
  const Outcome o = run(common + " --config " + config_path + " --out " + (dir / "r").string(), dir);
  ASSERT_EQ(o.status, 0) << o.err;
  const Outcome paper = run(common + " --out " + (dir / "p").string(), dir);
  ASSERT_EQ(paper.status, 0) << paper.err;

  int accepted_total = 0;
  for (double target : kTargets) {
    const std::string ddc = exp::run_name("ddc", target);
    // One progress line per DDC run: "refit <due> due, <trained> trained, <accepted> accepted".
    const std::regex line("run " + ddc + ": refit ([0-9]+) due, ([0-9]+) trained, ([0-9]+) accepted");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(o.err, m, line)) << o.err;
    const int due = std::stoi(m[1]), trained = std::stoi(m[2]), accepted = std::stoi(m[3]);
    EXPECT_EQ(due, 19) << "every 2 s of a 40 s run, after the tick at 2 s … 38 s";
    EXPECT_GE(trained, 1);
    EXPECT_LE(accepted, trained);
    accepted_total += accepted;
    // The refit CSV logs each due refit; accepted rows have a lower candidate loss.
    const std::string refits_path = (dir / "r" / (ddc + "_refits.csv")).string();
    std::ifstream refits(refits_path);
    std::string row;
    std::getline(refits, row);
    EXPECT_EQ(row, "time_s,outcome,recent_rows,train_windows,holdout_windows,current_loss_kmh2,"
                   "candidate_loss_kmh2");
    int rows = 0, accepted_rows = 0;
    double first_accepted_s = -1;
    while (std::getline(refits, row)) {
      ++rows;
      std::vector<std::string> f;
      std::stringstream fields(row);
      for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
      ASSERT_GE(f.size(), 5u) << row;
      if (f[1] == "accepted") {
        ASSERT_EQ(f.size(), 7u) << row;
        EXPECT_LT(std::stod(f[6]), std::stod(f[5])) << row;
        if (accepted_rows++ == 0) first_accepted_s = std::stod(f[0]);
      }
    }
    EXPECT_EQ(rows, due);
    EXPECT_EQ(accepted_rows, accepted);
    // Until the first swap the run is the paper's, tick for tick; PID runs are untouched.
    const auto with = ddc::ddcnet::read_stream_csv((dir / "r" / (ddc + ".csv")).string());
    const auto without = ddc::ddcnet::read_stream_csv((dir / "p" / (ddc + ".csv")).string());
    ASSERT_EQ(with.size(), kRunRows);
    ASSERT_EQ(without.size(), kRunRows);
    if (accepted > 0) {
      for (std::size_t k = 0; k < kRunRows && with[k].time_s <= first_accepted_s + 1e-9; ++k) {
        ASSERT_EQ(with[k].command_deg, without[k].command_deg) << "tick " << k;
      }
      bool differs = false;
      for (std::size_t k = 0; k < kRunRows; ++k) differs = differs || with[k].command_deg != without[k].command_deg;
      EXPECT_TRUE(differs) << ddc << ": the accepted model never drove the car";
    }
    const std::string pid = exp::run_name("pid1", target);
    EXPECT_EQ(slurp((dir / "r" / (pid + ".csv")).string()), slurp((dir / "p" / (pid + ".csv")).string()));
    EXPECT_FALSE(fs::exists(dir / "p" / (ddc + "_refits.csv"))) << "refit is off by default";
  }
  EXPECT_GE(accepted_total, 1) << o.err;
  // Every output of a run without refit is there too.
  for (const auto& entry : fs::directory_iterator(dir / "p")) {
    EXPECT_TRUE(fs::exists(dir / "r" / entry.path().filename())) << entry.path().filename();
  }
  const YAML::Node results = YAML::LoadFile((dir / "r" / "results.json").string());
  EXPECT_EQ(results["runs"].size(), kControllers.size() * kTargets.size());
}

}  // namespace
