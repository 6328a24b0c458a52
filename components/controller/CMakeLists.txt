# components/controller: the controller (DESIGN §1, §5).
#   controller_core — no DDS: DdcController, the controller's parameter declarations (shared by
#                     ddc_experiment and the node), target profiles, the safety supervisor and
#                     the per-tick control loop (modes, release ramp, model hot swap).
#   controller_node — the lifecycle node (links the runtime); tests run it in-process.
#   controller      — the executable.

add_library(controller_core
  src/control_loop.cpp
  src/controller_params.cpp
  src/ddc_controller.cpp
  src/mode.cpp
  src/predictive_mode.cpp
  src/safety.cpp
  src/target_profile.cpp
  src/trust_gate.cpp
  src/active_explorer.cpp
)
target_include_directories(controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(controller_core PUBLIC cxx_std_20)
target_link_libraries(controller_core
  PUBLIC control_core predictive_core ddcnet_core ddc_core
  PRIVATE ddc_warnings
)

add_library(controller_node
  src/controller_node.cpp
)
target_link_libraries(controller_node PUBLIC controller_core ddc_runtime PRIVATE ddc_warnings)

add_executable(controller src/main.cpp)
target_link_libraries(controller PRIVATE controller_node ddc_warnings)
