add_executable(test_can
  test_can_frame.cpp
  test_dbc_parser.cpp
  test_dbc_quirks.cpp
  test_dbc_codec.cpp
  test_real_dbc.cpp
  test_candump.cpp
  test_cannelloni_udp.cpp
  test_socketcan.cpp
  test_ddc_can_cli.cpp
)
target_link_libraries(test_can PRIVATE can_core ddc_can_cli GTest::gtest_main ddc_warnings)
target_compile_definitions(test_can PRIVATE
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_SHARED_DATA_DIR="${DDC_SHARED_DATA_DIR}"
  DDC_CAN_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(test_can TEST_PREFIX "can." DISCOVERY_TIMEOUT 60)
