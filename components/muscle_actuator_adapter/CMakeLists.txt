# muscle_actuator_adapter_core: the joint-to-muscle table (body image) and the adapter's
# command law. No DDS. (The adapter node comes later.)
add_library(muscle_actuator_adapter_core
  src/joint_muscle_table.cpp
)
target_include_directories(muscle_actuator_adapter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(muscle_actuator_adapter_core PRIVATE yaml-cpp ddc_warnings)
