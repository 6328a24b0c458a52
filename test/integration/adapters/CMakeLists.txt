# Adapter integration tests over loopback DDS (in-process nodes, domains 60–70; bench_adapters uses 74–79).
add_executable(test_integration_adapters
  test_muscle_actuator_adapter_node.cpp
  test_vehicle_can_adapter_node.cpp
)
target_link_libraries(test_integration_adapters PRIVATE
  vehicle_can_adapter_node muscle_actuator_adapter_node GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_adapters PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_integration_adapters
  TEST_PREFIX "integration.adapters."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
