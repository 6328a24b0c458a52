// plant_sim: the simulated Musashi ankle + COMS on the real interfaces (muscle topics, COMS CAN, clock).
//   plant_sim --params-file config/plant_sim.yaml --activate
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/plant_sim/plant_sim_node.hpp"

int main(int argc, char** argv) { return ddc::core::run_node<ddc::plant_sim::PlantSimNode>(argc, argv, "plant_sim"); }
