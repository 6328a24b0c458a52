# Static checks of files that are not compiled: docker/compose.yaml against bringup/sim.launch.yaml
# (GoogleTest, yaml-cpp), and docker-compose's own validation of compose.yaml (no engine needed).
add_executable(test_static_bringup
  stack_description.cpp
  test_compose_matches_launch.cpp
)
target_link_libraries(test_static_bringup PRIVATE yaml-cpp GTest::gtest_main ddc_warnings)
target_compile_definitions(test_static_bringup PRIVATE DDC_SOURCE_DIR="${DDC_SOURCE_DIR}")
gtest_discover_tests(test_static_bringup
  TEST_PREFIX "static."
  DISCOVERY_TIMEOUT 60)

# Debian's docker-compose 1.29 (scripts/setup.sh) parses and validates the file; skipped (77)
# where it is not installed.
add_test(NAME static.DockerComposeConfigIsValid
  COMMAND sh -c "command -v docker-compose >/dev/null || { echo 'docker-compose not installed'; exit 77; }; exec docker-compose -f docker/compose.yaml config -q"
  WORKING_DIRECTORY ${DDC_SOURCE_DIR})
set_tests_properties(static.DockerComposeConfigIsValid PROPERTIES SKIP_RETURN_CODE 77)
# The secure variant: compose.yaml with the compose.secure.yaml override, as `docker compose -f
# docker/compose.yaml -f docker/compose.secure.yaml up` merges them.
add_test(NAME static.DockerComposeSecureConfigIsValid
  COMMAND sh -c "command -v docker-compose >/dev/null || { echo 'docker-compose not installed'; exit 77; }; exec docker-compose -f docker/compose.yaml -f docker/compose.secure.yaml config -q"
  WORKING_DIRECTORY ${DDC_SOURCE_DIR})
set_tests_properties(static.DockerComposeSecureConfigIsValid PROPERTIES SKIP_RETURN_CODE 77)
