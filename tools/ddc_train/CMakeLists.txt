# ddc_train: trains DDC-Net on a stream CSV and writes a model file.
# The command-line logic lives in ddc_train_cli so the unit tests can call it.
add_library(ddc_train_cli STATIC src/cli.cpp)
target_include_directories(ddc_train_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddc_train_cli PUBLIC ddcnet_core trainer_core PRIVATE ddc_warnings)

add_executable(ddc_train src/main.cpp)
target_link_libraries(ddc_train PRIVATE ddc_train_cli ddc_warnings)

if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positive inside Eigen's AVX-512 code (see components/ddcnet).
  target_compile_options(ddc_train_cli PRIVATE -Wno-maybe-uninitialized)
endif()
