# bench_predictive (issue 17): the SPC and DeePC control steps at the paper's horizon.
add_executable(bench_predictive bench_predictive.cpp)
target_include_directories(bench_predictive PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(bench_predictive PRIVATE predictive_core benchmark::benchmark ddc_warnings)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives inside inlined Eigen code (see test/unit/ddcnet).
  set_source_files_properties(bench_predictive.cpp PROPERTIES
    COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-null-dereference")
endif()
