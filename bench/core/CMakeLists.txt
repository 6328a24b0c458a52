# bench_runtime: two-process round trips through the ddc runtime vs bare Fast DDS (UDP loopback, SHM).
add_executable(bench_runtime bench_runtime.cpp)
target_link_libraries(bench_runtime PRIVATE ddc_runtime benchmark::benchmark ddc_warnings)
target_include_directories(bench_runtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
