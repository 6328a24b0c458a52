# components/lifecycle_manager: nav2's lifecycle manager, plus the restore of respawned nodes.
#   lifecycle_manager_core — no DDS: the sequencing (startup/pause/resume/reset/shutdown), the
#                            bond monitor and the run-time parameter record.
#   lifecycle_manager_node — the node (links the runtime).
#   lifecycle_manager      — the executable.

add_library(lifecycle_manager_core
  src/lifecycle_manager_core.cpp
)
add_library(ddc::lifecycle_manager ALIAS lifecycle_manager_core)
target_include_directories(lifecycle_manager_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(lifecycle_manager_core PUBLIC cxx_std_20)
target_link_libraries(lifecycle_manager_core PUBLIC ddc_core PRIVATE ddc_warnings)

add_library(lifecycle_manager_node
  src/lifecycle_manager_node.cpp
)
target_link_libraries(lifecycle_manager_node PUBLIC lifecycle_manager_core ddc_runtime PRIVATE ddc_warnings)

add_executable(lifecycle_manager src/main.cpp)
target_link_libraries(lifecycle_manager PRIVATE lifecycle_manager_node ddc_warnings)
