// controller_params: config/controller.yaml → typed parameters (components/controller).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "ddc/controller/controller_params.hpp"
#include "ddc/core/parameter_file.hpp"

namespace {

using ddc::controller::ControllerParams;
using ddc::controller::load_controller_params;

/// A parameter file in the test's temporary directory, removed afterwards.
class ParamFile {
 public:
  explicit ParamFile(const std::string& body)
      : path_(testing::TempDir() + "/controller_" +
              testing::UnitTest::GetInstance()->current_test_info()->name() + ".yaml") {
    std::ofstream(path_) << body;
  }
  ~ParamFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string expect_error(const std::string& body) {
  const ParamFile file(body);
  try {
    load_controller_params(file.path());
  } catch (const std::exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << body;
  return {};
}

TEST(ControllerParams, ShippedFileLoads) {
  const ControllerParams p = load_controller_params(DDC_CONFIG_DIR "/controller.yaml");
  EXPECT_DOUBLE_EQ(p.control_period_s(), 0.2);
  EXPECT_GT(p.pid1.kp, 0.0);
  EXPECT_GT(p.pid2.t_delay_s, 0.0);
}

TEST(ControllerParams, ShippedDdcValuesAreThePapers) {
  const ControllerParams p = load_controller_params(DDC_CONFIG_DIR "/controller.yaml");
  EXPECT_EQ(p.ddc.optimizer.n_batch, 10);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.delta_u_batch_deg, 5.0);
  EXPECT_EQ(p.ddc.optimizer.n1, 10);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.beta1_deg, 3.0);
  EXPECT_EQ(p.ddc.optimizer.n2, 20);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.beta2_deg, 0.5);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.alpha, 30.0);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.u_min_deg, 0.0);
  EXPECT_DOUBLE_EQ(p.ddc.optimizer.u_max_deg, 50.0);
}

TEST(ControllerParams, SharedLimitsAndPeriodReachEveryMode) {
  const ParamFile file(
      "controller:\n  ros__parameters:\n    control_rate_hz: 10.0\n    u_min_deg: 2.0\n"
      "    u_max_deg: 40.0\n    pid1:\n      kp: 3.5\n");
  const ControllerParams p = load_controller_params(file.path());
  EXPECT_DOUBLE_EQ(p.pid1.kp, 3.5);
  EXPECT_DOUBLE_EQ(p.pid1.nominal_period_s, 0.1);
  EXPECT_DOUBLE_EQ(p.pid2.nominal_period_s, 0.1);
  for (double lo : {p.pid1.u_min_deg, p.pid2.u_min_deg, p.random.u_min_deg, p.ddc.optimizer.u_min_deg}) {
    EXPECT_DOUBLE_EQ(lo, 2.0);
  }
  for (double hi : {p.pid1.u_max_deg, p.pid2.u_max_deg, p.random.u_max_deg, p.ddc.optimizer.u_max_deg}) {
    EXPECT_DOUBLE_EQ(hi, 40.0);
  }
}

TEST(ControllerParams, RejectsAnUnknownKeyNamingItAndItsLine) {
  const std::string error =
      expect_error("controller:\n  ros__parameters:\n    pid1:\n      kq: 1.0\n");
  EXPECT_NE(error.find("pid1.kq"), std::string::npos) << error;
  EXPECT_NE(error.find(":4"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsANegativeGainNamingIt) {
  const std::string error =
      expect_error("controller:\n  ros__parameters:\n    pid2:\n      kp: -1.0\n");
  EXPECT_NE(error.find("pid2.kp"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsInvertedLimits) {
  const std::string error = expect_error(
      "controller:\n  ros__parameters:\n    u_min_deg: 30.0\n    u_max_deg: 10.0\n");
  EXPECT_NE(error.find("u_min_deg"), std::string::npos) << error;
}

TEST(ControllerParams, ShippedFileHasTheNodeParametersWithSafeDefaults) {
  ddc::core::ParameterStore store("controller");
  store.set_overrides(ddc::core::load_parameter_file(DDC_CONFIG_DIR "/controller.yaml", "controller"));
  ddc::controller::declare_controller_parameters(store);
  ddc::controller::declare_controller_node_parameters(store);
  EXPECT_TRUE(store.unused_overrides().empty());
  const ddc::controller::ControllerNodeParams p = ddc::controller::controller_node_params_from(store);
  EXPECT_EQ(p.mode, "idle");
  EXPECT_EQ(p.joint_name, "ankle_pitch");
  EXPECT_TRUE(p.model_file.empty());
  EXPECT_DOUBLE_EQ(p.safety.stale_timeout_s, 0.3);
  EXPECT_DOUBLE_EQ(p.safety.release_rate_dps, 200.0);
  EXPECT_DOUBLE_EQ(p.safety_rate_hz, 50.0);
  EXPECT_FALSE(p.safety.arm_on_activate) << "a cold start must wait for an operator";
}

TEST(ControllerParams, RejectsAnUnknownModeNamingIt) {
  const std::string error = expect_error("controller:\n  ros__parameters:\n    mode: cruise\n");
  EXPECT_NE(error.find("mode = 'cruise'"), std::string::npos) << error;
  EXPECT_NE(error.find("scheduled"), std::string::npos) << "the message lists every mode: " << error;
}

TEST(ControllerParams, DeclaringWithoutCheckingLeavesTheCombinationToTheRead) {
  ddc::core::ParameterStore store("controller");
  store.set_overrides({{{"u_min_deg", 40.0}, "test"}, {{"u_max_deg", 10.0}, "test"}});
  ddc::controller::declare_controller_parameters(store);  // no throw: every key is declared
  EXPECT_TRUE(store.has("ddc.offset.max_integral_kmh"));
  EXPECT_THROW(ddc::controller::controller_params_from(store), ddc::control::ControlError);
}

TEST(ControllerParams, ShippedScheduleIsTheExplorersDefaults) {
  ddc::core::ParameterStore store("controller");
  store.set_overrides(ddc::core::load_parameter_file(DDC_CONFIG_DIR "/controller.yaml", "controller"));
  ddc::controller::declare_controller_parameters(store);
  ddc::controller::declare_controller_node_parameters(store);
  EXPECT_TRUE(store.unused_overrides().empty());
  const ddc::controller::ScheduledModeParams p = ddc::controller::controller_node_params_from(store).scheduled;
  const ddc::control::ScheduledExplorerParams defaults;
  EXPECT_EQ(p.schedule.levels_kmh, defaults.schedule.levels_kmh);
  EXPECT_DOUBLE_EQ(p.schedule.dwell_min_s, defaults.schedule.dwell_min_s);
  EXPECT_DOUBLE_EQ(p.schedule.dwell_max_s, defaults.schedule.dwell_max_s);
  EXPECT_DOUBLE_EQ(p.schedule.dwell_per_kmh_s, defaults.schedule.dwell_per_kmh_s);
  EXPECT_DOUBLE_EQ(p.schedule.rest_s, defaults.schedule.rest_s);
  EXPECT_DOUBLE_EQ(p.schedule.budget_s, defaults.schedule.budget_s);
  EXPECT_EQ(p.schedule.seed, defaults.schedule.seed);
  EXPECT_EQ(p.release_at_rest, defaults.release_at_rest);
  EXPECT_DOUBLE_EQ(p.level_start_deg_per_kmh, defaults.level_start_deg_per_kmh);
  const ddc::controller::ScheduledModeParams code;  // the code defaults too
  EXPECT_EQ(code.release_at_rest, defaults.release_at_rest);
  EXPECT_DOUBLE_EQ(code.level_start_deg_per_kmh, defaults.level_start_deg_per_kmh);
  // And the file's values, not only the code defaults, are what the node reads.
  EXPECT_DOUBLE_EQ(std::get<double>(store.get("schedule.budget_s")), 60.0);
}

TEST(ControllerParams, ScheduleOverridesReachTheNodeParams) {
  ddc::core::ParameterStore store("controller");
  store.set_overrides({{{"schedule.levels_kmh", std::vector<double>{0.0, 3.0}}, "test"},
                       {{"schedule.budget_s", 8.0}, "test"},
                       {{"schedule.seed", std::int64_t{7}}, "test"},
                       {{"schedule.release_at_rest", false}, "test"},
                       {{"schedule.level_start_deg_per_kmh", 0.0}, "test"}});
  ddc::controller::declare_controller_node_parameters(store);
  const ddc::controller::ScheduledModeParams p = ddc::controller::controller_node_params_from(store).scheduled;
  EXPECT_EQ(p.schedule.levels_kmh, (std::vector<double>{0.0, 3.0}));
  EXPECT_DOUBLE_EQ(p.schedule.budget_s, 8.0);
  EXPECT_EQ(p.schedule.seed, 7u);
  EXPECT_FALSE(p.release_at_rest);
  EXPECT_DOUBLE_EQ(p.level_start_deg_per_kmh, 0.0);
}

TEST(ControllerParams, RejectsADwellMinAboveItsMaxNamingIt) {
  const std::string error = expect_error(
      "controller:\n  ros__parameters:\n    schedule:\n      dwell_min_s: 7.0\n      dwell_max_s: 6.0\n");
  EXPECT_NE(error.find("schedule.dwell_min_s"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsAnEmptyScheduleNamingIt) {
  const std::string error = expect_error("controller:\n  ros__parameters:\n    schedule:\n      levels_kmh: []\n");
  EXPECT_NE(error.find("schedule.levels_kmh"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsANegativeLevelNamingIt) {
  const std::string error =
      expect_error("controller:\n  ros__parameters:\n    schedule:\n      levels_kmh: [0.0, -1.0]\n");
  EXPECT_NE(error.find("schedule.levels_kmh"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsALevelAboveTheTargetLimitNamingIt) {
  const std::string error = expect_error(
      "controller:\n  ros__parameters:\n    target_max_kmh: 12.0\n    schedule:\n      levels_kmh: [0.0, 5.0, 15.0]\n");
  EXPECT_NE(error.find("schedule.levels_kmh[2]"), std::string::npos) << error;
  EXPECT_NE(error.find("target_max_kmh"), std::string::npos) << error;
}

TEST(ControllerParams, RejectsAZeroBudgetAndANegativeLevelStartNamingThem) {
  std::string error = expect_error("controller:\n  ros__parameters:\n    schedule:\n      budget_s: 0.0\n");
  EXPECT_NE(error.find("schedule.budget_s"), std::string::npos) << error;
  error = expect_error("controller:\n  ros__parameters:\n    schedule:\n      level_start_deg_per_kmh: -0.5\n");
  EXPECT_NE(error.find("schedule.level_start_deg_per_kmh"), std::string::npos) << error;
}

TEST(ControllerParams, TakesANegativeSeedAsTheBitsOfAUint64Seed) {
  // ddc_experiment's derived seeds are uint64 (half above 2^63); a node parameter is int64.
  const ParamFile file("controller:\n  ros__parameters:\n    random:\n      seed: -3\n    ddc:\n      seed: -1\n");
  const ControllerParams p = load_controller_params(file.path());
  EXPECT_EQ(p.random.seed, std::numeric_limits<std::uint64_t>::max() - 2);
  EXPECT_EQ(p.ddc.optimizer.seed, std::numeric_limits<std::uint64_t>::max());
}

TEST(ControllerParams, AcceptsModeScheduled) {
  const ParamFile file("controller:\n  ros__parameters:\n    mode: scheduled\n");
  EXPECT_NO_THROW(load_controller_params(file.path()));
}

TEST(ControllerParams, RejectsAWrongType) {
  const std::string error =
      expect_error("controller:\n  ros__parameters:\n    ddc:\n      n1: many\n");
  EXPECT_NE(error.find("ddc.n1"), std::string::npos) << error;
}

}  // namespace
