# ddc_launch end to end with the example talker: dry run, list, output, respawn, ordered
# lifecycle shutdown, kill -9 of the launcher, launch-time errors. Domains 100..114.
add_executable(test_integration_launch
  test_launch.cpp
)
target_link_libraries(test_integration_launch PRIVATE GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_launch PRIVATE
  DDC_LAUNCH_PATH="$<TARGET_FILE:ddc_launch>"
  DDC_TALKER_PATH="$<TARGET_FILE:ddc_example_talker>"
  DDC_LAUNCH_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  DDC_SOURCE_DIR="${DDC_SOURCE_DIR}"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
target_include_directories(test_integration_launch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
add_dependencies(test_integration_launch ddc_launch ddc_example_talker)
if(TARGET ddc_container)  # the container tests skip without it
  target_compile_definitions(test_integration_launch PRIVATE DDC_CONTAINER_PATH="$<TARGET_FILE:ddc_container>")
  add_dependencies(test_integration_launch ddc_container)
endif()
gtest_discover_tests(test_integration_launch
  TEST_PREFIX "integration.launch."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180)
