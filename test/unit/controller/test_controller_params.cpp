// controller_params: config/controller.yaml → typed parameters (components/controller).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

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
}

TEST(ControllerParams, DeclaringWithoutCheckingLeavesTheCombinationToTheRead) {
  ddc::core::ParameterStore store("controller");
  store.set_overrides({{{"u_min_deg", 40.0}, "test"}, {{"u_max_deg", 10.0}, "test"}});
  ddc::controller::declare_controller_parameters(store);  // no throw: every key is declared
  EXPECT_TRUE(store.has("ddc.offset.max_integral_kmh"));
  EXPECT_THROW(ddc::controller::controller_params_from(store), ddc::control::ControlError);
}

TEST(ControllerParams, RejectsAWrongType) {
  const std::string error =
      expect_error("controller:\n  ros__parameters:\n    ddc:\n      n1: many\n");
  EXPECT_NE(error.find("ddc.n1"), std::string::npos) << error;
}

}  // namespace
