#pragma once
/// @file
/// `ddc_container`: several nodes in one process on one Context (one DDS participant), as
/// rclcpp_components' component_container. Each loaded node keeps its own name, parameters,
/// lifecycle services, heartbeat and executor thread; the container is itself a node serving
/// `<container>/_container/load_node`, `…/unload_node` and `…/list_nodes` (ROS 2's names).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ddc/container/plugin_registry.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/core/runtime/node.hpp"

namespace ddc::container {

/// What to load: a LoadNode request without DDS.
struct LoadRequest {
  std::string plugin_name;
  std::string node_name;       ///< "" = the plugin's default name
  std::string node_namespace;  ///< "", "ns" or "/ns"
  std::vector<std::string> parameter_files;
  std::vector<core::Parameter> parameters;  ///< win over the files
  bool activate = false;
};

/// "ns" + "name" → "ns/name"; "" + "name" → "name" (slashes at either end dropped).
std::string full_node_name(const std::string& node_namespace, const std::string& node_name);

/// Constructs (and starts) the node of @p request on @p context: file overrides in order, then
/// the request's parameters. @throws std::runtime_error naming the plugin, file or parameter
/// for an unknown plugin, a bad file, a bad value, or a parameter the node does not declare —
/// in every case nothing is left loaded.
std::shared_ptr<core::Node> construct_node(const std::shared_ptr<core::Context>& context, const LoadRequest& request);
/// The same for overrides already read (e.g. by parse_parameter_args), named @p full_name.
std::shared_ptr<core::Node> construct_node(const std::shared_ptr<core::Context>& context, const Plugin& plugin,
                                           const std::string& full_name,
                                           std::vector<core::ParameterOverride> overrides);

class ComponentContainer : public core::Node {
 public:
  struct Loaded {
    std::uint64_t unique_id = 0;
    std::string full_name;
    std::string plugin_name;
    std::shared_ptr<core::Node> node;
  };

  ComponentContainer(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~ComponentContainer() override;

  /// @return the loaded node's entry. @throws std::runtime_error as construct_node, for a name
  /// already loaded, or when activation fails (the node is then unloaded again).
  const Loaded& load(const LoadRequest& request);
  /// Shuts @p unique_id down through its lifecycle and destroys it. @throws std::runtime_error
  /// when no node has that id.
  void unload(std::uint64_t unique_id);
  const std::vector<Loaded>& loaded() const { return loaded_; }
  /// Stops serving, then shuts every loaded node down through its lifecycle in reverse load
  /// order and destroys it. Idempotent.
  void unload_all();

 private:
  void shut_down(Loaded& entry);

  std::vector<Loaded> loaded_;  ///< in load order; touched only on the executor (or after stop())
  std::uint64_t next_id_ = 1;
  std::vector<std::shared_ptr<void>> services_;
};

}  // namespace ddc::container
