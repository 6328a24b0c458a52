# components/can: CAN frames, the DBC parser and codec, and the transports (SocketCAN,
# cannelloni UDP, candump logs). No DDS: the vehicle adapter node wraps this library.

add_library(can_core
  src/can_frame.cpp
  src/candump.cpp
  src/cannelloni.cpp
  src/checks.cpp
  src/dbc_codec.cpp
  src/dbc_database.cpp
  src/dbc_lexer.cpp
  src/dbc_parser.cpp
  src/socketcan_transport.cpp
  src/udp_transport.cpp
)
add_library(ddc::can ALIAS can_core)
target_include_directories(can_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(can_core PUBLIC cxx_std_20)
target_link_libraries(can_core PRIVATE yaml-cpp ddc_warnings)

# The fuzzers (fuzz/) link can_core; instrument it too, so they see inside the parser.
if(DDC_BUILD_FUZZERS)
  target_compile_options(can_core PRIVATE -fsanitize=address,undefined,fuzzer-no-link
                                           -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  target_link_options(can_core PUBLIC -fsanitize=address,undefined)
endif()
