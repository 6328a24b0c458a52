// muscle_actuator_adapter: musashi/joint_command → musashi/muscle_command, musashi/muscle_state → musashi/joint_state.
//   muscle_actuator_adapter --params-file config/muscle_actuator_adapter.yaml --activate
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/muscle_actuator_adapter/muscle_actuator_adapter_node.hpp"

int main(int argc, char** argv) {
  return ddc::core::run_node<ddc::muscle::MuscleActuatorAdapterNode>(argc, argv, "muscle_actuator_adapter");
}
