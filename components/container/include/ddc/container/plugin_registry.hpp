#pragma once
/// @file
/// The nodes ddc_container can load, by plugin name (rclcpp_components' registration, as a
/// plain table: every entry is written out in plugin_registry.cpp, so nothing depends on
/// static initialisers that a linker may drop from a static library).

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/core/runtime/node.hpp"

namespace ddc::container {

/// Builds and starts a node (make_node): the same constructor its own executable runs.
using NodeFactory = std::function<std::shared_ptr<core::Node>(std::shared_ptr<core::Context>, core::NodeOptions)>;

struct Plugin {
  std::string name;               ///< e.g. "ddc::controller::ControllerNode"
  std::string default_node_name;  ///< the name its own executable gives it, e.g. "controller"
  NodeFactory factory;
};

/// Every plugin, in a fixed order.
const std::vector<Plugin>& plugins();
/// The plugin called @p name, or nullptr.
const Plugin* find_plugin(std::string_view name);
/// "a, b, c": every plugin name, for error messages.
std::string plugin_names();

}  // namespace ddc::container
