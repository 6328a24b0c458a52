add_executable(test_muscle_actuator_adapter test_joint_muscle_table.cpp)
# plant_core only supplies the nominal geometry for a realistic round-trip table.
target_link_libraries(test_muscle_actuator_adapter PRIVATE muscle_actuator_adapter_core plant_core GTest::gtest_main ddc_warnings)
target_compile_definitions(test_muscle_actuator_adapter PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_muscle_actuator_adapter DISCOVERY_TIMEOUT 60)

# The adapter's command shaping and joint state estimation (no DDS).
add_executable(test_muscle_adapter_logic test_muscle_adapter_logic.cpp)
target_link_libraries(test_muscle_adapter_logic PRIVATE muscle_actuator_adapter_core GTest::gtest_main ddc_warnings)
target_compile_definitions(test_muscle_adapter_logic PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_muscle_adapter_logic DISCOVERY_TIMEOUT 60)
