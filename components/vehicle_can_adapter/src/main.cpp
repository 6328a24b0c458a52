// vehicle_can_adapter: COMS CAN frames (SocketCAN, cannelloni UDP or a candump log) → vehicle/state.
//   vehicle_can_adapter --params-file config/vehicle_can_adapter.yaml --activate
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"

int main(int argc, char** argv) {
  return ddc::core::run_node<ddc::vehicle_can_adapter::VehicleCanAdapterNode>(argc, argv, "vehicle_can_adapter");
}
