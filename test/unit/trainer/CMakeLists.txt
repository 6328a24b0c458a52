# Unit tests of trainer_core (no DDS).
add_executable(test_trainer
  test_training_job.cpp
)
target_link_libraries(test_trainer PRIVATE trainer_core GTest::gtest_main ddc_warnings)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(test_trainer PRIVATE -Wno-maybe-uninitialized)  # Eigen, see components/ddcnet
endif()
gtest_discover_tests(test_trainer
  TEST_PREFIX "unit.trainer."
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
