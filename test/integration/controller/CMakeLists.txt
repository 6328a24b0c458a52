# Controller node integration tests over loopback DDS in sim time (in-process node, domains 170–178, 200–202, 215–216, 220–221).
add_executable(test_integration_controller
  test_controller_node.cpp
)
target_include_directories(test_integration_controller PRIVATE ${DDC_SOURCE_DIR}/test/integration/adapters)
target_link_libraries(test_integration_controller PRIVATE controller_node GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_controller PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_integration_controller
  TEST_PREFIX "integration.controller."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
