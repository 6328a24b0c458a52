# components/container: ddc_container (rclcpp_components' component_container on this runtime).
#   container_node — the plugin table (every node of components/*, explicitly) and the
#                    ComponentContainer node; it links every node library.
#   ddc_container  — the executable.

add_library(container_node
  src/component_container.cpp
  src/plugin_registry.cpp
)
target_include_directories(container_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(container_node
  PUBLIC ddc_runtime
  PRIVATE
    controller_node
    vehicle_can_adapter_node
    muscle_actuator_adapter_node
    plant_sim_node
    dataset_recorder_node
    trainer_node
    lifecycle_manager_node
    ddc_example_talker_node
    ddc_warnings
)

add_executable(ddc_container src/main.cpp)
target_link_libraries(ddc_container PRIVATE container_node ddc_warnings)
