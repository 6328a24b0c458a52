# ddc_warnings: an INTERFACE target that every first-party target links PRIVATE.
# Warnings are errors for our code only; generated IDL code and system headers
# (Eigen, Fast DDS, yaml-cpp, GoogleTest) are excluded.
add_library(ddc_warnings INTERFACE)
target_compile_options(ddc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wimplicit-fallthrough
  -Werror)
