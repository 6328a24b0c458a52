add_executable(bench_can bench_can.cpp)
target_link_libraries(bench_can PRIVATE can_core benchmark::benchmark ddc_warnings)
target_compile_definitions(bench_can PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}" DDC_SHARED_DATA_DIR="${DDC_SHARED_DATA_DIR}")
