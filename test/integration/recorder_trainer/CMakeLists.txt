# dataset_recorder and trainer over loopback DDS (in-process nodes, plus the dataset_recorder
# executable for the SIGKILL test). Domains 90–93, 150–153, 156–159 (refit) and
# 210–212 (ensembles).
add_executable(test_integration_recorder_trainer
  test_dataset_recorder_node.cpp
  test_trainer_node.cpp
  test_trainer_refit.cpp
  test_trainer_ensemble.cpp
)
target_include_directories(test_integration_recorder_trainer PRIVATE
  ${DDC_SOURCE_DIR}/test/integration/adapters
  ${DDC_SOURCE_DIR}/test/integration
  ${DDC_SOURCE_DIR}/test/unit/trainer)
target_link_libraries(test_integration_recorder_trainer PRIVATE
  dataset_recorder_node trainer_node GTest::gtest_main ddc_warnings)
target_compile_definitions(test_integration_recorder_trainer PRIVATE
  DDC_RECORDER_PATH="$<TARGET_FILE:dataset_recorder>"
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(test_integration_recorder_trainer PRIVATE -Wno-maybe-uninitialized)  # Eigen
endif()
add_dependencies(test_integration_recorder_trainer dataset_recorder)
gtest_discover_tests(test_integration_recorder_trainer
  TEST_PREFIX "integration.recorder_trainer."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
