# Unit tests of controller_core: DdcController, the controller parameters, target profiles, the
# safety supervisor and the control loop of the node (no DDS).
add_executable(test_controller
  test_control_loop.cpp
  test_ddc_controller.cpp
  test_controller_params.cpp
  test_safety.cpp
  test_target_profile.cpp
  test_predictive_mode.cpp
  test_trust_gate.cpp
  test_online_adaptation.cpp
  test_active_explorer.cpp
)
target_compile_definitions(test_controller PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
target_link_libraries(test_controller PRIVATE controller_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_controller DISCOVERY_TIMEOUT 60)
