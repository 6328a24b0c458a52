# ddcctl: introspection and lifecycle/parameter control of a running system (ros2 CLI style).
add_executable(ddcctl
  src/graph.cpp
  src/main.cpp
)
target_link_libraries(ddcctl PRIVATE ddc_runtime ddc_warnings)
