# Discovery without multicast (a Fast DDS discovery server, issue 11 item 9; domains 40–47) and
# the stack across two hosts (two network namespaces joined by a veth pair, item 10; domains
# 48–54). Both create network namespaces with iproute2 and skip where they cannot (not root).
find_program(DDC_FAST_DISCOVERY_SERVER fast-discovery-server)  # fastdds-tools
if(NOT DDC_FAST_DISCOVERY_SERVER)
  set(DDC_FAST_DISCOVERY_SERVER "")
endif()

add_executable(discovery_probe discovery_probe.cpp)
target_link_libraries(discovery_probe PRIVATE ddc_runtime ddc_warnings)

set(ddc_netns_executables
  ddc_example_talker ddcctl discovery_probe plant_sim vehicle_can_adapter muscle_actuator_adapter
  controller dataset_recorder trainer)
set(ddc_netns_paths
  DDC_SOURCE_DIR="${DDC_SOURCE_DIR}"
  DDC_CONTAINER_PROFILE="${DDC_SOURCE_DIR}/docker/fastdds_udp.xml"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml"  # process.hpp
  DDC_FAST_DISCOVERY_SERVER="${DDC_FAST_DISCOVERY_SERVER}"
  DDC_TALKER_PATH="$<TARGET_FILE:ddc_example_talker>"
  DDC_DDCCTL_PATH="$<TARGET_FILE:ddcctl>"
  DDC_DISCOVERY_PROBE_PATH="$<TARGET_FILE:discovery_probe>"
  DDC_PLANT_SIM_PATH="$<TARGET_FILE:plant_sim>"
  DDC_VEHICLE_CAN_ADAPTER_PATH="$<TARGET_FILE:vehicle_can_adapter>"
  DDC_MUSCLE_ACTUATOR_ADAPTER_PATH="$<TARGET_FILE:muscle_actuator_adapter>"
  DDC_CONTROLLER_PATH="$<TARGET_FILE:controller>"
  DDC_DATASET_RECORDER_PATH="$<TARGET_FILE:dataset_recorder>"
  DDC_TRAINER_PATH="$<TARGET_FILE:trainer>")

foreach(test_name IN ITEMS discovery_server across_hosts)
  add_executable(test_integration_${test_name} test_${test_name}.cpp)
  target_include_directories(test_integration_${test_name} PRIVATE ${DDC_SOURCE_DIR}/test/integration)
  target_link_libraries(test_integration_${test_name} PRIVATE GTest::gtest_main ddc_warnings)
  target_compile_definitions(test_integration_${test_name} PRIVATE ${ddc_netns_paths})
  add_dependencies(test_integration_${test_name} ${ddc_netns_executables})
  gtest_discover_tests(test_integration_${test_name}
    TEST_PREFIX "integration.${test_name}."
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 180)
endforeach()
