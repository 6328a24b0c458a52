# launch_core: parser, substitutions, conditions, includes, scoping, errors, exec resolution.
add_executable(test_launch_core
  test_parser.cpp
  test_substitution.cpp
  test_exec_resolver.cpp
)
target_link_libraries(test_launch_core PRIVATE launch_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_launch_core TEST_PREFIX "unit.launch." DISCOVERY_TIMEOUT 60)
