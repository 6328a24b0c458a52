# components/vehicle_can_adapter: COMS CAN → vehicle/state.
#   vehicle_can_adapter_core — no DDS: the state tracker (checks, filtered acceleration,
#                              staleness) and the receive-only transport factory.
#   vehicle_can_adapter_node — the lifecycle node (links the runtime); tests run it in-process.
#   vehicle_can_adapter      — the executable.

add_library(vehicle_can_adapter_core
  src/receive_transport.cpp
  src/vehicle_state_tracker.cpp
)
add_library(ddc::vehicle_can_adapter ALIAS vehicle_can_adapter_core)
target_include_directories(vehicle_can_adapter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(vehicle_can_adapter_core PUBLIC cxx_std_20)
target_link_libraries(vehicle_can_adapter_core PUBLIC can_core PRIVATE ddc_warnings)

add_library(vehicle_can_adapter_node
  src/vehicle_can_adapter_node.cpp
)
target_link_libraries(vehicle_can_adapter_node PUBLIC vehicle_can_adapter_core ddc_runtime PRIVATE ddc_warnings)

add_executable(vehicle_can_adapter src/main.cpp)
target_link_libraries(vehicle_can_adapter PRIVATE vehicle_can_adapter_node ddc_warnings)
