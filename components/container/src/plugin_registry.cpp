#include "ddc/container/plugin_registry.hpp"

#include "ddc/controller/controller_node.hpp"
#include "ddc/dataset_recorder/dataset_recorder_node.hpp"
#include "ddc/lifecycle_manager/lifecycle_manager_node.hpp"
#include "ddc/muscle_actuator_adapter/muscle_actuator_adapter_node.hpp"
#include "ddc/plant_sim/plant_sim_node.hpp"
#include "ddc/trainer/trainer_node.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"
#include "talker_node.hpp"

namespace ddc::container {

namespace {

template <class NodeT>
Plugin plugin(std::string name, std::string default_node_name) {
  return Plugin{std::move(name), std::move(default_node_name),
                [](std::shared_ptr<core::Context> context, core::NodeOptions options) {
                  return std::static_pointer_cast<core::Node>(core::make_node<NodeT>(std::move(context), std::move(options)));
                }};
}

}  // namespace

const std::vector<Plugin>& plugins() {
  // Default node names are those of each component's main.cpp.
  static const std::vector<Plugin> table = {
      plugin<controller::ControllerNode>("ddc::controller::ControllerNode", "controller"),
      plugin<vehicle_can_adapter::VehicleCanAdapterNode>("ddc::vehicle_can_adapter::VehicleCanAdapterNode",
                                                         "vehicle_can_adapter"),
      // The class lives in ddc::muscle; the plugin is named after its component, like the others.
      plugin<muscle::MuscleActuatorAdapterNode>("ddc::muscle_actuator_adapter::MuscleActuatorAdapterNode",
                                                "muscle_actuator_adapter"),
      plugin<plant_sim::PlantSimNode>("ddc::plant_sim::PlantSimNode", "plant_sim"),
      plugin<dataset_recorder::DatasetRecorderNode>("ddc::dataset_recorder::DatasetRecorderNode", "dataset_recorder"),
      plugin<trainer::TrainerNode>("ddc::trainer::TrainerNode", "trainer"),
      plugin<lifecycle_manager::LifecycleManagerNode>("ddc::lifecycle_manager::LifecycleManagerNode",
                                                      "lifecycle_manager"),
      plugin<examples::Talker>("ddc::examples::Talker", "talker"),
  };
  return table;
}

const Plugin* find_plugin(std::string_view name) {
  for (const Plugin& p : plugins()) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::string plugin_names() {
  std::string out;
  for (const Plugin& p : plugins()) out += (out.empty() ? "" : ", ") + p.name;
  return out;
}

}  // namespace ddc::container
