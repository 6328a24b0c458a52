# components/controller: controller_core — the DDC mode behind control::Controller and the
# controller's parameter declarations (shared by ddc_experiment and the controller node).
# No DDS here; the node (later) is a thin shell over this library.

add_library(controller_core
  src/controller_params.cpp
  src/ddc_controller.cpp
)
target_include_directories(controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(controller_core PUBLIC cxx_std_20)
target_link_libraries(controller_core
  PUBLIC control_core ddcnet_core ddc_core
  PRIVATE ddc_warnings
)
