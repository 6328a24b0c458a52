# plant_sim integration tests over loopback DDS and UDP (in-process nodes, domains 80–88).
add_executable(test_integration_plant_sim
  test_plant_sim_node.cpp
)
target_include_directories(test_integration_plant_sim PRIVATE ${DDC_SOURCE_DIR}/test/integration/adapters)
target_link_libraries(test_integration_plant_sim PRIVATE
  plant_sim_node vehicle_can_adapter_node GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_plant_sim PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_integration_plant_sim
  TEST_PREFIX "integration.plant_sim."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
