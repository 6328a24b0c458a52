cmake_minimum_required(VERSION 3.22)
project(ddc_drive VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
option(DDC_BUILD_TESTS      "Build GoogleTest unit and integration tests" ON)
option(DDC_BUILD_BENCHMARKS "Build Google Benchmark programs in bench/"  ON)
option(DDC_BUILD_FUZZERS    "Build libFuzzer targets (needs clang)"      OFF)
# Target ISA. x86-64-v3 (AVX2 + FMA) rather than -march=native: GCC 12.2 with AVX-512
# (-march=native on these machines, or x86-64-v4) miscompiles a braced std::vector<double>
# initializer ({k, k, 0.0, 0.0} becomes {k, k, k, k}); v3 is correct and as fast for our
# matrix sizes. Empty = the compiler's default ISA.
set(DDC_MARCH "x86-64-v3" CACHE STRING "Value for -march= (empty: compiler default)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ccache, when installed (scripts/setup.sh installs it): rebuilds in another build directory
# (sanitizer, fuzz, a second checkout) reuse the objects compiled once. DDC_CCACHE=OFF to skip.
option(DDC_CCACHE "Compile through ccache when it is installed" ON)
find_program(DDC_CCACHE_PROGRAM ccache)
if(DDC_CCACHE AND DDC_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # Paths relative to the source tree, so another checkout or build directory hits the cache.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 ${DDC_CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DdcWarnings)
include(DdcSanitize)  # DDC_SANITIZE=address,undefined | thread

# ---------------------------------------------------------------------------
# Dependencies: Debian bookworm packages only (scripts/setup.sh installs them)
# ---------------------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Threads REQUIRED)

if(DDC_MARCH)
  add_compile_options(-march=${DDC_MARCH})
endif()

if(DDC_BUILD_FUZZERS)
  # Instrument every first-party library for coverage and sanitizers, so that the fuzzers
  # see (and ASan/UBSan check) the code under test, not only the fuzz entry points.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(DDC_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
endif()
if(DDC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Source and build locations that tests and tools may need at run time.
set(DDC_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(DDC_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/config)
# ../shared/data/dbc is outside the project; tests skip when it is absent.
get_filename_component(DDC_SHARED_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data ABSOLUTE)

# ---------------------------------------------------------------------------
# Layout (DESIGN §2). Every list is explicit; no globbing.
# ---------------------------------------------------------------------------
set(DDC_COMPONENTS
  core
  mcap  # MCAP files: ddc_mcap (writer, reader, recover; no DDS)
  security  # DDS-Security files: OpenSSL checks, plugin properties (issue 15)
  ddcnet
  control
  plant
  can
  muscle_actuator_adapter
  vehicle_can_adapter
  controller
  plant_sim
  dataset_recorder
  trainer
  launch  # ROS 2 launch files: launch_core + ddc_launch
  lifecycle_manager  # nav2's lifecycle manager: lifecycle_manager_core + lifecycle_manager
  foxglove_bridge  # Foxglove WebSocket bridge: foxglove_bridge_core + foxglove_bridge
)
set(DDC_TOOLS
  ddcctl
  ddc_train
  ddc_experiment
  ddc_stack_experiment
  ddc_can
  ddc_bag  # MCAP recordings: info, play, record, recover
)
set(DDC_BENCHES
  core
  ddcnet
  predictive
  plant
  can
  experiment
  adapters
  stack
  foxglove
  mcap
  soak  # issue 15: bench/soak (a program, not a Google Benchmark)
)

add_subdirectory(idl)
foreach(component IN LISTS DDC_COMPONENTS)
  add_subdirectory(components/${component})
endforeach()
# ddc_container: a component without a unit-test directory (its tests are integration tests).
add_subdirectory(components/container)
foreach(tool IN LISTS DDC_TOOLS)
  add_subdirectory(tools/${tool})
endforeach()

# `cmake --install` (docker/Dockerfile: prefix /opt/ddc): executables in bin/, parameter files
# and launch files in share/ddc/, whose config/… paths resolve with share/ddc as working directory.
set(DDC_INSTALLED_EXECUTABLES
  plant_sim vehicle_can_adapter muscle_actuator_adapter controller dataset_recorder trainer
  lifecycle_manager ddc_container ddc_launch foxglove_bridge
  ddcctl ddc_train ddc_experiment ddc_stack_experiment ddc_can ddc_bag
)
foreach(executable IN LISTS DDC_INSTALLED_EXECUTABLES)
  if(TARGET ${executable})  # entries of components/tools not in this build are skipped
    install(TARGETS ${executable} RUNTIME DESTINATION bin)
  endif()
endforeach()
install(DIRECTORY config bringup DESTINATION share/ddc)

if(DDC_BUILD_TESTS)
  # The ctest properties of a test that runs a whole stack against wall time (README.md, "Tests
  # that take turns"): one such test at a time; in a sanitizer build, alone on the machine (an
  # instrumented stack beside instrumented CPU-bound tests, load 17 on 2 cores, went stale).
  set(DDC_LAUNCHED_STACK_PROPERTIES RESOURCE_LOCK launched_stack)
  if(DDC_SANITIZE)
    list(APPEND DDC_LAUNCHED_STACK_PROPERTIES RUN_SERIAL TRUE)
  endif()
  foreach(component IN LISTS DDC_COMPONENTS)
    add_subdirectory(test/unit/${component})
  endforeach()
  add_subdirectory(test/integration)
  add_subdirectory(test/integration/raw)  # raw CDR endpoints
  add_subdirectory(test/integration/mcap)  # session.mcap, ddc_bag play
  add_subdirectory(test/integration/adapters)
  add_subdirectory(test/integration/plant_sim)
  add_subdirectory(test/integration/recorder_trainer)
  add_subdirectory(test/integration/controller)
  add_subdirectory(test/integration/stack)
  add_subdirectory(test/integration/lifecycle_manager)
  add_subdirectory(test/integration/container)
  add_subdirectory(test/static)
  add_subdirectory(test/integration/discovery)
  add_subdirectory(test/integration/launch)
  add_subdirectory(test/integration/foxglove_bridge)
  add_subdirectory(test/integration/security)
  add_subdirectory(test/e2e)
  add_subdirectory(test/node)  # Node tests with Foxglove's decoders (skipped without node_modules)
  add_subdirectory(test/node/foxglove)  # foxglove_bridge with @foxglove/ws-protocol's client
endif()

if(DDC_BUILD_BENCHMARKS)
  foreach(bench IN LISTS DDC_BENCHES)
    add_subdirectory(bench/${bench})
  endforeach()
endif()

if(DDC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
