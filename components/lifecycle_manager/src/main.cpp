// lifecycle_manager: starts, watches and restores the nodes of node_names (nav2's lifecycle manager).
//   lifecycle_manager -p node_names:="[plant_sim, controller]" -p autostart:=true
//   ddcctl lifecycle-manager is-active
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/lifecycle_manager/lifecycle_manager_node.hpp"

int main(int argc, char** argv) {
  return ddc::core::run_node<ddc::lifecycle_manager::LifecycleManagerNode>(argc, argv, "lifecycle_manager");
}
