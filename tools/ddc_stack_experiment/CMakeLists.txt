# tools/ddc_stack_experiment: the paper's protocol on the live stack, through DDS only.
#   stack_experiment_client — StackClient (typed access to the nodes' services and topics) and
#                             the protocol; a DDS client, so not a _core library (tests call it)
#   ddc_stack_experiment    — the CLI
add_library(stack_experiment_client
  src/stack_client.cpp
  src/stack_protocol.cpp
)
target_include_directories(stack_experiment_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(stack_experiment_client
  PUBLIC ddc_runtime experiment_core
  PRIVATE ddc_warnings)

add_executable(ddc_stack_experiment src/main.cpp)
target_compile_definitions(ddc_stack_experiment PRIVATE DDC_CONFIG_DIR="${DDC_CONFIG_DIR}")
target_link_libraries(ddc_stack_experiment PRIVATE stack_experiment_client ddc_warnings)
