# Unit tests of ddcnet_core and the ddc_train command line.
add_executable(test_ddcnet
  test_network.cpp
  test_stream.cpp
  test_model_io.cpp
  test_train.cpp
  test_optimizer.cpp
  test_cli.cpp
  test_closed_loop.cpp
  test_state_layout.cpp
  test_offset.cpp
  test_model_choice.cpp
  test_refit.cpp
  test_ensemble_io.cpp
  test_arx.cpp
  test_adapt.cpp
)
target_link_libraries(test_ddcnet PRIVATE ddcnet_core ddc_train_cli GTest::gtest_main ddc_warnings)
gtest_discover_tests(test_ddcnet TEST_PREFIX "ddcnet." DISCOVERY_TIMEOUT 60)
set(ddcnet_test_sources
  test_network.cpp test_stream.cpp test_model_io.cpp test_train.cpp test_optimizer.cpp
  test_cli.cpp test_closed_loop.cpp test_state_layout.cpp test_offset.cpp test_model_choice.cpp test_refit.cpp
  test_ensemble_io.cpp test_arx.cpp test_adapt.cpp)

# Separate binary: it replaces malloc to count heap allocations (glibc interposition), which
# sanitizer builds (DDC_BUILD_FUZZERS, DDC_SANITIZE) own themselves, so it is left out there.
if(NOT DDC_BUILD_FUZZERS AND NOT DDC_SANITIZE)
  add_executable(test_ddcnet_allocation test_allocation.cpp)
  target_link_libraries(test_ddcnet_allocation PRIVATE ddcnet_core GTest::gtest_main ddc_warnings)
  gtest_discover_tests(test_ddcnet_allocation TEST_PREFIX "ddcnet." DISCOVERY_TIMEOUT 60)
  list(APPEND ddcnet_test_sources test_allocation.cpp)
endif()

if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives inside inlined Eigen code (AVX-512 packets; empty-matrix data
  # pointers), not about the tests' code. Set on the sources so they come after
  # ddc_warnings' -Wnull-dereference.
  set_source_files_properties(${ddcnet_test_sources} PROPERTIES
    COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-null-dereference")
endif()

# The executable itself: a bad dataset gives a non-zero exit and names the file.
add_test(NAME ddcnet.ddc_train_exits_non_zero_on_missing_dataset
  COMMAND ddc_train --dataset ${CMAKE_CURRENT_BINARY_DIR}/no_such_stream.csv
                    --out ${CMAKE_CURRENT_BINARY_DIR}/unused.model)
set_tests_properties(ddcnet.ddc_train_exits_non_zero_on_missing_dataset PROPERTIES WILL_FAIL TRUE)
add_test(NAME ddcnet.ddc_train_names_missing_dataset
  COMMAND ddc_train --dataset ${CMAKE_CURRENT_BINARY_DIR}/no_such_stream.csv
                    --out ${CMAKE_CURRENT_BINARY_DIR}/unused.model)
set_tests_properties(ddcnet.ddc_train_names_missing_dataset PROPERTIES
  PASS_REGULAR_EXPRESSION "no_such_stream.csv: cannot open stream CSV for reading")
