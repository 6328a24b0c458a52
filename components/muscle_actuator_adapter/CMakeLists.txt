# muscle_actuator_adapter_core: the joint-to-muscle table (body image) and the adapter's
# command law. No DDS. (The adapter node comes later.)
add_library(muscle_actuator_adapter_core
  src/joint_muscle_table.cpp
  src/joint_state_estimator.cpp
  src/muscle_command_shaper.cpp
)
target_include_directories(muscle_actuator_adapter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(muscle_actuator_adapter_core PRIVATE yaml-cpp ddc_warnings)

# The adapter node (links the runtime; tests run it in-process) and its executable.
add_library(muscle_actuator_adapter_node
  src/muscle_actuator_adapter_node.cpp
)
target_link_libraries(muscle_actuator_adapter_node PUBLIC muscle_actuator_adapter_core ddc_runtime PRIVATE ddc_warnings)

add_executable(muscle_actuator_adapter src/main.cpp)
target_link_libraries(muscle_actuator_adapter PRIVATE muscle_actuator_adapter_node ddc_warnings)
