# Integration tests over loopback DDS (each test its own ROS_DOMAIN_ID). Later issues add files.
add_executable(test_integration_core
  test_ddcctl_two_process.cpp
  test_dispatch.cpp
  test_executor.cpp
  test_runtime_in_process.cpp
)
target_link_libraries(test_integration_core PRIVATE ddc_runtime GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_core PRIVATE
  DDC_TALKER_PATH="$<TARGET_FILE:ddc_example_talker>"
  DDC_DDCCTL_PATH="$<TARGET_FILE:ddcctl>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml"
  DDC_SHM_PROFILE="${DDC_CONFIG_DIR}/dds/shm.xml"
  DDC_QOS_PROFILES="${DDC_CONFIG_DIR}/dds/qos_profiles.xml")
add_dependencies(test_integration_core ddc_example_talker ddcctl)
# TIMEOUT 300: a DdcctlTwoProcess test runs a dozen ddcctl processes; under TSan on a loaded
# machine one took 94 s (a bound only: the tests take seconds on a quiet machine).
gtest_discover_tests(test_integration_core
  TEST_PREFIX "integration.core."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
