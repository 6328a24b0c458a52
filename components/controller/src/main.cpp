// controller: the velocity controller (idle | random | pid1 | pid2 | ddc | scheduled) with its safety release.
//   controller --params-file config/controller.yaml --activate
#include "ddc/controller/controller_node.hpp"
#include "ddc/core/runtime/run_node.hpp"

int main(int argc, char** argv) { return ddc::core::run_node<ddc::controller::ControllerNode>(argc, argv, "controller"); }
