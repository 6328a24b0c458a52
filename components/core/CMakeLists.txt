# components/core: the node runtime.
#   ddc_core    — no DDS: lifecycle state machine, parameters and parameter files, logging.
#   ddc_runtime — the DDS half (see the section at the end).

add_library(ddc_core
  src/lifecycle.cpp
  src/log.cpp
  src/parameter_file.cpp
  src/parameters.cpp
)
add_library(ddc::core ALIAS ddc_core)
target_include_directories(ddc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(ddc_core PUBLIC cxx_std_20)
target_link_libraries(ddc_core
  PUBLIC Threads::Threads
  PRIVATE yaml-cpp ddc_warnings
)

