# foxglove_bridge on the launched sim stack, with Foxglove's own client and decoders (issue 16).
# Domain 11, can_port 7011, WebSocket port 8776. About 40 s on a loaded 2-core machine.
ddc_add_node_test(NAME node.foxglove_bridge
  FILE ${CMAKE_CURRENT_SOURCE_DIR}/test_foxglove_bridge.mjs
  ARGS $<TARGET_FILE:ddc_launch> ${DDC_SOURCE_DIR} ${DDC_CONFIG_DIR}/dds/udp_loopback.xml 11
  TIMEOUT 300
  LABELS e2e)
# One launched stack at a time (DDC_LAUNCHED_STACK_PROPERTIES: README.md, "Tests that take turns").
set_tests_properties(node.foxglove_bridge PROPERTIES ${DDC_LAUNCHED_STACK_PROPERTIES})
if(DDC_SANITIZE)
  # Under TSan the bridge serving two clients at factor 10 was CPU-bound (vehicle/state at 26 Hz
  # of sim time on the fast client): the test measures a slow client's effect, not the build's
  # speed, so a sanitizer build runs the stack in real time.
  set_tests_properties(node.foxglove_bridge PROPERTIES ENVIRONMENT "DDC_REAL_TIME_FACTOR=1.0")
endif()
