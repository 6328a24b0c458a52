# ddc_container over loopback DDS: loading talkers, their services and parameters, unloading,
# errors, and ddcctl component.
add_executable(test_integration_container
  test_container.cpp
)
target_include_directories(test_integration_container PRIVATE ${CMAKE_SOURCE_DIR}/test/integration)
target_link_libraries(test_integration_container PRIVATE ddc_runtime GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_container PRIVATE
  DDC_CONTAINER_PATH="$<TARGET_FILE:ddc_container>"
  DDC_DDCCTL_PATH="$<TARGET_FILE:ddcctl>"
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
add_dependencies(test_integration_container ddc_container ddcctl)
gtest_discover_tests(test_integration_container
  TEST_PREFIX "integration.container."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180)
