# Unit tests of control_core: PID1, PID2, Random, StateEstimator and the metrics.
add_executable(test_control
  test_state_estimator.cpp
  test_pid1.cpp
  test_pid2.cpp
  test_random_explorer.cpp
  test_metrics.cpp
)
target_link_libraries(test_control PRIVATE control_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_control DISCOVERY_TIMEOUT 60)
