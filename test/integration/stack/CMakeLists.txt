# Whole-stack integration tests (issue 6): plant_sim + vehicle_can_adapter + muscle_actuator_adapter
# + controller (+ dataset_recorder + trainer) over loopback DDS and UDP CAN, everything but
# plant_sim on its sim time. In-process nodes from the shipped parameter files, plus the
# vehicle_can_adapter executable for the SIGKILL test. Domains 180–189.
add_executable(test_integration_stack
  test_stack.cpp
)
target_include_directories(test_integration_stack PRIVATE
  ${DDC_SOURCE_DIR}/test/integration/adapters
  ${DDC_SOURCE_DIR}/test/integration)
target_link_libraries(test_integration_stack PRIVATE
  plant_sim_node vehicle_can_adapter_node muscle_actuator_adapter_node controller_node
  dataset_recorder_node trainer_node GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_stack PRIVATE
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_VEHICLE_CAN_ADAPTER_PATH="$<TARGET_FILE:vehicle_can_adapter>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
add_dependencies(test_integration_stack vehicle_can_adapter)
if(DDC_SANITIZE)
  target_compile_definitions(test_integration_stack PRIVATE DDC_SANITIZED=1)  # RecordTrainDrive's factor
endif()
# One launched stack at a time (DDC_LAUNCHED_STACK_PROPERTIES: README.md, "Tests that take turns").
gtest_discover_tests(test_integration_stack
  TEST_PREFIX "integration.stack."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 ${DDC_LAUNCHED_STACK_PROPERTIES})
