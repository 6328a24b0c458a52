# Benchmarks of the simulated experiment.
add_executable(bench_experiment bench_experiment.cpp)
target_compile_definitions(bench_experiment PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
target_link_libraries(bench_experiment PRIVATE experiment_core benchmark::benchmark ddc_warnings)
