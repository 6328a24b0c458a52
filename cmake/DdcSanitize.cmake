# DDC_SANITIZE: build every target (first-party code, generated IDL code, tests, tools) with
# GCC's or clang's sanitizers. Two supported values, one per build directory:
#   -DDDC_SANITIZE=address,undefined   (build-asan)   ASan + UBSan, any report fails the run
#   -DDDC_SANITIZE=thread              (build-tsan)   TSan
# Run-time options (suppression files for the uninstrumented Fast DDS library, halt on the
# first report) are compiled into every executable by sanitizers/sanitizer_defaults.cpp, so a plain
# `ctest` in the build directory applies them; ASAN_OPTIONS / TSAN_OPTIONS / UBSAN_OPTIONS in
# the environment still add to or override them. scripts/sanitize.sh builds and runs.
set(DDC_SANITIZE "" CACHE STRING
    "Sanitizers for every target: address,undefined | thread (empty: none)")
if(DDC_SANITIZE)
  if(DDC_BUILD_FUZZERS)
    message(FATAL_ERROR "DDC_SANITIZE and DDC_BUILD_FUZZERS are separate builds (fuzzers bring ASan + UBSan)")
  endif()
  if(NOT DDC_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "DDC_SANITIZE=${DDC_SANITIZE}: use address,undefined or thread")
  endif()
  # -O1 (instead of the build type's -O3; the last -O wins): the sanitizers' usual level, about
  # a third less compile time on our Eigen-heavy code; -g1: line tables for the reports'
  # stack traces at a fraction of -g's compile cost.
  add_compile_options(-fsanitize=${DDC_SANITIZE} -fno-omit-frame-pointer -g1 -O1)
  if(DDC_SANITIZE MATCHES "undefined")
    # A UBSan finding fails the test instead of printing and going on.
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  add_link_options(-fsanitize=${DDC_SANITIZE})
  # The defaults are an OBJECT library linked into every executable (link_libraries applies to
  # every target defined after this point; libraries ignore the objects they do not use).
  add_library(ddc_sanitizer_defaults OBJECT ${CMAKE_CURRENT_LIST_DIR}/sanitizers/sanitizer_defaults.cpp)
  target_compile_definitions(ddc_sanitizer_defaults PRIVATE
    DDC_SANITIZER_SUPPRESSIONS_DIR="${CMAKE_CURRENT_LIST_DIR}/sanitizers")
  link_libraries(ddc_sanitizer_defaults)
endif()
if(DDC_SANITIZE STREQUAL "thread" AND DDC_BUILD_TESTS)
  # The interceptor of sanitizer_defaults.cpp is what lets TSan see Fast DDS's timed locks; this
  # check fails (a TSan report, exit status 66) if it stops working.
  add_executable(tsan_timed_mutex_check ${CMAKE_CURRENT_LIST_DIR}/sanitizers/tsan_timed_mutex_check.cpp)
  add_test(NAME sanitize.tsan_sees_timed_mutex_locks COMMAND tsan_timed_mutex_check)
endif()
