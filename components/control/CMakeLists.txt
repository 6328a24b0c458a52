# control_core: PID1, PID2, Random, the state estimator and the tracking metrics (DESIGN §5),
# plus the scheduled explorer and data coverage (beyond the paper).
# No DDS: the controller node and ddc_experiment link it.
add_library(control_core
  src/checks.cpp
  src/tick_interval.cpp
  src/state_estimator.cpp
  src/pid1.cpp
  src/pid2.cpp
  src/random_explorer.cpp
  src/metrics.cpp
  src/scheduled_explorer.cpp
  src/coverage.cpp
)
target_include_directories(control_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(control_core PRIVATE ddc_warnings)
