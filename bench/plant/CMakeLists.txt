add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE plant_core benchmark::benchmark ddc_warnings)
target_compile_definitions(bench_plant PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
