# End-to-end tests of the simulated experiment: the ddc_experiment binary and its library.
add_executable(test_experiment
  test_experiment.cpp
)
target_compile_definitions(test_experiment PRIVATE
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_EXPERIMENT_BINARY="$<TARGET_FILE:ddc_experiment>"
)
target_link_libraries(test_experiment PRIVATE experiment_core yaml-cpp GTest::gtest_main ddc_warnings)
add_dependencies(test_experiment ddc_experiment)
gtest_discover_tests(test_experiment DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
