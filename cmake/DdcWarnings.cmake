# ddc_warnings: an INTERFACE target that every first-party target links PRIVATE.
# Warnings are errors for our code only; generated IDL code and system headers
# (Eigen, Fast DDS, yaml-cpp, GoogleTest) are excluded.
add_library(ddc_warnings INTERFACE)
target_compile_options(ddc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wimplicit-fallthrough
  -Werror)
if(DDC_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12's flow analysis at the sanitizers' -O1 reports uninitialized members inside
  # libstdc++'s own std::regex and std::function (false positives seen in test_keystore.cpp);
  # the ordinary builds keep the warning as an error.
  target_compile_options(ddc_warnings INTERFACE -Wno-maybe-uninitialized)
endif()
if(DDC_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # asio's completion handlers (websocketpp, in foxglove_bridge) call std::atomic_thread_fence,
  # which TSan does not model, and GCC 12 warns at every such call (-Wtsan). A report it causes
  # would show up in the run; the warning itself says nothing about our code.
  target_compile_options(ddc_warnings INTERFACE -Wno-tsan)
endif()
