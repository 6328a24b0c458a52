# Unit tests of controller_core: DdcController and the controller parameters.
add_executable(test_controller
  test_ddc_controller.cpp
  test_controller_params.cpp
)
target_compile_definitions(test_controller PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
target_link_libraries(test_controller PRIVATE controller_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_controller DISCOVERY_TIMEOUT 60)
