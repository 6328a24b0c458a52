# bench_stack: sensor-to-command latency through the running stack (CAN frame in at
# vehicle_can_adapter -> musashi/joint_command out of the controller, over DDS) and the
# controller's solve time in the running node, with the nodes in this process or as the real
# executables in child processes (issue 6), or both loaded into one ddc_container (issue 11).
add_executable(bench_stack bench_stack.cpp)
target_link_libraries(bench_stack PRIVATE vehicle_can_adapter_node controller_node
                                          benchmark::benchmark ddc_warnings)
target_compile_definitions(bench_stack PRIVATE
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_VEHICLE_CAN_ADAPTER_PATH="$<TARGET_FILE:vehicle_can_adapter>"
  DDC_CONTROLLER_PATH="$<TARGET_FILE:controller>"
  DDC_CONTAINER_PATH="$<TARGET_FILE:ddc_container>")
add_dependencies(bench_stack vehicle_can_adapter controller ddc_container)
target_include_directories(bench_stack PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
