# tools/ddc_can: cantools-like CLI over can_core (dump, decode, listen, send, replay).
#   ddc_can_cli — the commands as a library, so test_can can run them
#   ddc_can     — the executable

add_library(ddc_can_cli src/cli.cpp)
target_include_directories(ddc_can_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ddc_can_cli PUBLIC can_core PRIVATE ddc_warnings)

add_executable(ddc_can src/main.cpp)
target_link_libraries(ddc_can PRIVATE ddc_can_cli ddc_warnings)
