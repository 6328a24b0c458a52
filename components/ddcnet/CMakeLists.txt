# ddcnet_core: DDC-Net (network, training, model file, control optimizer, stream CSV).
# No DDS: links Eigen only.
add_library(ddcnet_core
  src/stream.cpp
  src/network.cpp
  src/folded_network.cpp
  src/model.cpp
  src/model_io.cpp
  src/train.cpp
  src/optimizer.cpp
  src/ensemble.cpp
  src/ensemble_io.cpp
  src/arx.cpp
  src/state_history.cpp
  src/offset_estimator.cpp
  src/refit.cpp
  src/adapt.cpp
)
target_include_directories(ddcnet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ddcnet_core PUBLIC Eigen3::Eigen PRIVATE ddc_warnings)
# GCC 12 reports false "may be used uninitialized" inside Eigen's AVX-512 packet code
# (-march=native on this machine); the warning is not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(ddcnet_core PRIVATE -Wno-maybe-uninitialized)
endif()
