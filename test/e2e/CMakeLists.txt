# End-to-end tests of the simulated experiment: the ddc_experiment binary and its library.
add_executable(test_experiment
  test_experiment.cpp
)
target_compile_definitions(test_experiment PRIVATE
  DDC_CONFIG_DIR="${DDC_CONFIG_DIR}"
  DDC_EXPERIMENT_BINARY="$<TARGET_FILE:ddc_experiment>"
)
target_link_libraries(test_experiment PRIVATE experiment_core yaml-cpp GTest::gtest_main ddc_warnings)
add_dependencies(test_experiment ddc_experiment)
gtest_discover_tests(test_experiment DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The launched stack (issue 11): ddc_launch bringup/sim.launch.yaml, driven by ddc_stack_experiment
# and ddcctl from outside; kill -9 and the lifecycle manager's restore. Domains 21–22.
add_executable(test_bringup
  test_bringup.cpp
)
target_include_directories(test_bringup PRIVATE ${DDC_SOURCE_DIR}/test/integration
  ${DDC_SOURCE_DIR}/test/integration/adapters)
target_compile_definitions(test_bringup PRIVATE
  DDC_SOURCE_DIR="${DDC_SOURCE_DIR}"
  DDC_LAUNCH_BINARY="$<TARGET_FILE:ddc_launch>"
  DDC_STACK_EXPERIMENT_BINARY="$<TARGET_FILE:ddc_stack_experiment>"
  DDCCTL_BINARY="$<TARGET_FILE:ddcctl>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
if(DDC_SANITIZE)
  # (not a $<BOOL:…> generator expression: the comma of address,undefined would split it)
  target_compile_definitions(test_bringup PRIVATE DDC_SANITIZED=1)
endif()
target_link_libraries(test_bringup PRIVATE stack_experiment_client yaml-cpp GTest::gtest_main ddc_warnings)
add_dependencies(test_bringup ddc_launch ddc_stack_experiment ddcctl lifecycle_manager plant_sim
  vehicle_can_adapter muscle_actuator_adapter dataset_recorder trainer controller foxglove_bridge)
if(DDC_SANITIZE)
  set(DDC_BRINGUP_TIMEOUT 1200)  # the protocol at real-time factor 1 (test_bringup.cpp)
else()
  set(DDC_BRINGUP_TIMEOUT 400)
endif()
# DDC_LAUNCHED_STACK_PROPERTIES (top-level CMakeLists.txt): the tests that run a whole stack
# against wall time take turns, and run alone in a sanitizer build (README.md, "Tests that take turns").
gtest_discover_tests(test_bringup TEST_PREFIX "e2e." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT ${DDC_BRINGUP_TIMEOUT} ${DDC_LAUNCHED_STACK_PROPERTIES})

# Fault injection over the launched stack (issue 15 item 2, docs/faults.md). One ctest entry per
# fixture: the faults of a fixture share one launched stack (one process). Domains 217–219.
add_executable(test_faults
  test_faults.cpp
)
target_include_directories(test_faults PRIVATE ${DDC_SOURCE_DIR}/test/integration
  ${DDC_SOURCE_DIR}/test/integration/adapters ${DDC_SOURCE_DIR}/test/unit/ddcnet)
target_compile_definitions(test_faults PRIVATE
  DDC_SOURCE_DIR="${DDC_SOURCE_DIR}"
  DDC_LAUNCH_BINARY="$<TARGET_FILE:ddc_launch>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml")
target_link_libraries(test_faults PRIVATE stack_experiment_client ddcnet_core GTest::gtest_main ddc_warnings)
add_dependencies(test_faults ddc_launch lifecycle_manager plant_sim vehicle_can_adapter muscle_actuator_adapter
  dataset_recorder trainer controller foxglove_bridge)
foreach(fixture signals kill disk)
  if(fixture STREQUAL "signals")
    set(filter "SignalFaults.*")
  elseif(fixture STREQUAL "kill")
    set(filter "KillFaults.*")
  else()
    set(filter "DiskFull.*")
  endif()
  add_test(NAME faults.${fixture} COMMAND test_faults --gtest_filter=${filter})
  set_tests_properties(faults.${fixture} PROPERTIES TIMEOUT 400 LABELS faults ${DDC_LAUNCHED_STACK_PROPERTIES})
endforeach()
# The stack with DDS-Security (issue 15): bringup/sim_secure.launch.yaml with a keystore from
# scripts/make_security.sh, intruders on joint_command, ddcctl with and without the operator
# identity; the same intruder on the plain stack. Domains 30–31.
add_executable(test_secure_bringup
  test_secure_bringup.cpp
)
target_include_directories(test_secure_bringup PRIVATE ${DDC_SOURCE_DIR}/test/integration
  ${DDC_SOURCE_DIR}/test/integration/adapters)
target_compile_definitions(test_secure_bringup PRIVATE
  DDC_SOURCE_DIR="${DDC_SOURCE_DIR}"
  DDC_LAUNCH_BINARY="$<TARGET_FILE:ddc_launch>"
  DDCCTL_BINARY="$<TARGET_FILE:ddcctl>"
  DDC_UDP_LOOPBACK_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback.xml"
  DDC_UDP_UNICAST_PROFILE="${DDC_CONFIG_DIR}/dds/udp_loopback_unicast.xml")
target_link_libraries(test_secure_bringup PRIVATE stack_experiment_client GTest::gtest_main ddc_warnings)
add_dependencies(test_secure_bringup ddc_launch ddcctl lifecycle_manager plant_sim
  vehicle_can_adapter muscle_actuator_adapter dataset_recorder trainer controller foxglove_bridge)
# The secure stack's own test (label secure_stack: `ctest -L secure_stack` runs it alone) was left
# out of the default run until it passed 10 runs in a row (as it since has): with Fast DDS
# 2.9.1's default discovery a pair of secure participants discovered at the same moment never
# authenticated (a race in its SecurityManager, README "Secure bringup"); the test runs the
# stack on unicast-only discovery (config/dds/udp_loopback_unicast.xml), which avoids it.
add_test(NAME e2e.SecureBringup.WithoutSecurityTheSameIntruderReachesTheMuscleAdapter
  COMMAND test_secure_bringup --gtest_filter=SecureBringup.WithoutSecurityTheSameIntruderReachesTheMuscleAdapter)
add_test(NAME e2e.SecureBringup.ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter
  COMMAND test_secure_bringup --gtest_filter=SecureBringup.ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter)
if(DDC_SANITIZE)
  target_compile_definitions(test_secure_bringup PRIVATE DDC_SANITIZED=1)  # real-time factor 1
  set(DDC_SECURE_TIMEOUT 1200)
else()
  set(DDC_SECURE_TIMEOUT 400)
endif()
set_tests_properties(e2e.SecureBringup.WithoutSecurityTheSameIntruderReachesTheMuscleAdapter
  e2e.SecureBringup.ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter PROPERTIES TIMEOUT ${DDC_SECURE_TIMEOUT}
  ${DDC_LAUNCHED_STACK_PROPERTIES})
set_tests_properties(e2e.SecureBringup.ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter PROPERTIES LABELS secure_stack)
if(DDC_SANITIZE MATCHES "address")
  # Fast DDS 2.9.1's PKI-DH leaks a remote's certificate per repeated handshake (the file says
  # where); the suppression applies to these tests' processes only.
  set_tests_properties(e2e.SecureBringup.WithoutSecurityTheSameIntruderReachesTheMuscleAdapter
    e2e.SecureBringup.ClosesTheLoopAndNoIntruderReachesTheMuscleAdapter PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${DDC_SOURCE_DIR}/cmake/sanitizers/lsan_fastdds_security.supp")
endif()
