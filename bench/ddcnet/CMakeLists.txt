# bench_ddcnet: control step, training run, and network passes of DDC-Net.
add_executable(bench_ddcnet bench_ddcnet.cpp)
target_include_directories(bench_ddcnet PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(bench_ddcnet PRIVATE ddcnet_core benchmark::benchmark ddc_warnings)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives inside inlined Eigen code (see test/unit/ddcnet).
  set_source_files_properties(bench_ddcnet.cpp PROPERTIES
    COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-null-dereference")
endif()

# bench_robust: issue 12's training, online adaptation and the controller step of its options.
add_executable(bench_robust bench_robust.cpp)
target_include_directories(bench_robust PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(bench_robust PRIVATE controller_core benchmark::benchmark ddc_warnings)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(bench_robust.cpp PROPERTIES
    COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-null-dereference")
endif()
