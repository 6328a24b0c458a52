# tools/ddc_bag: `ros2 bag` for our MCAP files — info, play (back onto DDS with the recorded
# timing), record (ad-hoc, any topic found on the graph), recover (a file cut short by a kill).
#   ddc_bag_cli — the commands as a library (tests call play/info directly too)
#   ddc_bag     — the executable (CLI11)
find_package(CLI11 REQUIRED)

add_library(ddc_bag_cli src/bag.cpp)
target_include_directories(ddc_bag_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ddc_bag_cli PUBLIC ddc_mcap ddc_runtime PRIVATE ddc_warnings)

add_executable(ddc_bag src/main.cpp)
target_link_libraries(ddc_bag PRIVATE ddc_bag_cli CLI11::CLI11 ddc_warnings)
if(DDC_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 in the TSan build (-O1) reports a "potential null pointer dereference" inside
  # libstdc++'s std::string move, inlined from CLI11's CLI::detail::split: not our code, and
  # the ordinary and ASan builds do not see it. A source property comes after the target's
  # warning flags on the command line, so this one file is compiled without that warning.
  set_source_files_properties(src/main.cpp PROPERTIES COMPILE_OPTIONS -Wno-null-dereference)
endif()
