# Unit tests of dataset_recorder_core (no DDS).
add_executable(test_dataset_recorder
  test_files.cpp
  test_metadata.cpp
  test_recorder.cpp
  test_stream_row_builder.cpp
)
target_link_libraries(test_dataset_recorder PRIVATE dataset_recorder_core GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_dataset_recorder
  TEST_PREFIX "unit.dataset_recorder."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
