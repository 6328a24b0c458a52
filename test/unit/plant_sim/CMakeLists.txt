# plant_sim_core unit tests (no DDS): pacer, COMS frame builder, muscle-command matching, send transports.
add_executable(test_plant_sim
  test_coms_frame_builder.cpp
  test_muscle_command.cpp
  test_send_transport.cpp
  test_sim_pacer.cpp
)
# vehicle_can_adapter_core (DDS-free) decodes the frames exactly as the adapter does.
target_link_libraries(test_plant_sim PRIVATE plant_sim_core vehicle_can_adapter_core GTest::gtest_main ddc_warnings)
target_compile_definitions(test_plant_sim PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_plant_sim TEST_PREFIX "plant_sim." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
