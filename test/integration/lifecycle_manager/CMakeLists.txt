# The lifecycle manager against real node processes (talkers) over loopback DDS.
add_executable(test_integration_lifecycle_manager
  test_lifecycle_manager.cpp
)
target_include_directories(test_integration_lifecycle_manager PRIVATE ${CMAKE_SOURCE_DIR}/test/integration)
target_link_libraries(test_integration_lifecycle_manager PRIVATE ddc_runtime GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_lifecycle_manager PRIVATE
  DDC_TALKER_PATH="$<TARGET_FILE:ddc_example_talker>"
  DDC_LIFECYCLE_MANAGER_PATH="$<TARGET_FILE:lifecycle_manager>"
  DDC_DDCCTL_PATH="$<TARGET_FILE:ddcctl>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml"
  DDC_UDP_UNICAST_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback_unicast.xml"
  DDC_MAKE_SECURITY="${DDC_SOURCE_DIR}/scripts/make_security.sh"
  DDC_TRAINER_PATH="$<TARGET_FILE:trainer>"
  DDC_TRAINER_PARAMS="${DDC_CONFIG_DIR}/trainer.yaml")
add_dependencies(test_integration_lifecycle_manager ddc_example_talker lifecycle_manager ddcctl trainer)
# Bond timeouts and a 10 s discovery bound against wall time: one such test at a time
# (DDC_LAUNCHED_STACK_PROPERTIES: README.md, "Tests that take turns").
gtest_discover_tests(test_integration_lifecycle_manager
  TEST_PREFIX "integration.lifecycle_manager."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180 ${DDC_LAUNCHED_STACK_PROPERTIES})
