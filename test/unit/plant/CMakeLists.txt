add_executable(test_plant
  test_plant.cpp
  test_plant_elements.cpp
  test_plant_params.cpp
)
target_link_libraries(test_plant PRIVATE plant_core GTest::gtest_main ddc_warnings)
target_compile_definitions(test_plant PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
gtest_discover_tests(test_plant DISCOVERY_TIMEOUT 60)

# Separate binary: it replaces the global operator new to count allocations.
add_executable(test_plant_allocation test_plant_allocation.cpp)
target_link_libraries(test_plant_allocation PRIVATE plant_core GTest::gtest_main ddc_warnings)
target_compile_definitions(test_plant_allocation PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # The counting operator new/delete pair malloc and free on purpose (GCC warns at the
  # sanitizer builds' -O1), as test_predictive's.
  target_compile_options(test_plant_allocation PRIVATE -Wno-mismatched-new-delete)
endif()
gtest_discover_tests(test_plant_allocation DISCOVERY_TIMEOUT 60)
