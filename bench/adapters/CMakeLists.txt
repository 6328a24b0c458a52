add_executable(bench_adapters bench_adapters.cpp)
target_link_libraries(bench_adapters PRIVATE vehicle_can_adapter_node muscle_actuator_adapter_core
                                             benchmark::benchmark ddc_warnings)
target_compile_definitions(bench_adapters PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
target_include_directories(bench_adapters PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
