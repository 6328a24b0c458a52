// trainer: serves ~/train (stream CSV or recorder session → DDC-Net), publishes trainer/progress
// and the latched trainer/model.
//   trainer --params-file config/trainer.yaml --activate
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/trainer/trainer_node.hpp"

int main(int argc, char** argv) { return ddc::core::run_node<ddc::trainer::TrainerNode>(argc, argv, "trainer"); }
