add_executable(test_core
  test_lifecycle.cpp
  test_log.cpp
  test_parameter_file.cpp
  test_parameters.cpp
)
target_link_libraries(test_core PRIVATE ddc_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60)
