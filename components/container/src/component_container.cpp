#include "ddc/container/component_container.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/service.hpp"

namespace ddc::container {

namespace {
namespace srv = ddc_srvs::srv;

std::string trimmed_slashes(std::string text) {
  while (!text.empty() && text.front() == '/') text.erase(text.begin());
  while (!text.empty() && text.back() == '/') text.pop_back();
  return text;
}
}  // namespace

std::string full_node_name(const std::string& node_namespace, const std::string& node_name) {
  const std::string ns = trimmed_slashes(node_namespace), name = trimmed_slashes(node_name);
  return ns.empty() ? name : ns + "/" + name;
}

std::shared_ptr<core::Node> construct_node(const std::shared_ptr<core::Context>& context, const LoadRequest& request) {
  const Plugin* plugin = find_plugin(request.plugin_name);
  if (plugin == nullptr) {
    throw std::runtime_error("unknown plugin '" + request.plugin_name + "' (known: " + plugin_names() + ")");
  }
  const std::string full = full_node_name(request.node_namespace,
                                          request.node_name.empty() ? plugin->default_node_name : request.node_name);
  std::vector<core::ParameterOverride> overrides;
  for (const std::string& file : request.parameter_files) {
    std::vector<core::ParameterOverride> from_file = core::load_parameter_file(file, full);
    overrides.insert(overrides.end(), std::make_move_iterator(from_file.begin()), std::make_move_iterator(from_file.end()));
  }
  for (const core::Parameter& p : request.parameters) overrides.push_back({p, "load_node parameters"});
  return construct_node(context, *plugin, full, std::move(overrides));
}

std::shared_ptr<core::Node> construct_node(const std::shared_ptr<core::Context>& context, const Plugin& plugin,
                                           const std::string& full_name,
                                           std::vector<core::ParameterOverride> overrides) {
  try {
    core::validate_node_name(full_name);
  } catch (const std::exception& e) {
    throw std::runtime_error("node name '" + full_name + "': " + e.what());
  }
  core::NodeOptions options;
  options.name = full_name;
  options.parameter_overrides = std::move(overrides);
  std::shared_ptr<core::Node> node;
  try {
    node = plugin.factory(context, std::move(options));
  } catch (const std::exception& e) {
    throw std::runtime_error("node '" + full_name + "' (" + plugin.name + "): " + e.what());
  }
  const std::vector<core::ParameterOverride> unused = node->parameters().unused_overrides();
  if (!unused.empty()) {
    std::string text;
    for (const core::ParameterOverride& o : unused) {
      text += (text.empty() ? "" : "; ") + o.source + ": parameter '" + o.parameter.name + "' is not declared by node '" +
              full_name + "' (" + plugin.name + ")";
    }
    throw std::runtime_error(text);  // `node` goes with the exception: nothing stays loaded
  }
  return node;
}

ComponentContainer::ComponentContainer(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  services_.push_back(create_service<srv::LoadNode_Request, srv::LoadNode_Response>(
      "~/_container/load_node", [this](const srv::LoadNode_Request& req) {
        srv::LoadNode_Response reply;
        LoadRequest request;
        request.plugin_name = req.plugin_name();
        request.node_name = req.node_name();
        request.node_namespace = req.node_namespace();
        request.parameter_files = req.parameter_files();
        request.activate = req.activate();
        try {
          for (const auto& p : req.parameters()) request.parameters.push_back({p.name(), core::from_msg(p.value())});
          const Loaded& entry = load(request);
          reply.success(true);
          reply.full_node_name(entry.full_name);
          reply.unique_id(entry.unique_id);
        } catch (const std::exception& e) {
          log().error("load_node " + req.plugin_name() + " failed: " + e.what());
          reply.success(false);
          reply.error_message(e.what());
        }
        return reply;
      }));
  services_.push_back(create_service<srv::UnloadNode_Request, srv::UnloadNode_Response>(
      "~/_container/unload_node", [this](const srv::UnloadNode_Request& req) {
        srv::UnloadNode_Response reply;
        try {
          unload(req.unique_id());
          reply.success(true);
        } catch (const std::exception& e) {
          reply.success(false);
          reply.error_message(e.what());
        }
        return reply;
      }));
  services_.push_back(create_service<srv::ListNodes_Request, srv::ListNodes_Response>(
      "~/_container/list_nodes", [this](const srv::ListNodes_Request&) {
        srv::ListNodes_Response reply;
        for (const Loaded& entry : loaded_) {
          reply.full_node_names().push_back(entry.full_name);
          reply.unique_ids().push_back(entry.unique_id);
          reply.plugin_names().push_back(entry.plugin_name);
        }
        return reply;
      }));
}

ComponentContainer::~ComponentContainer() { unload_all(); }

const ComponentContainer::Loaded& ComponentContainer::load(const LoadRequest& request) {
  const Plugin* plugin = find_plugin(request.plugin_name);
  const std::string full = full_node_name(
      request.node_namespace, request.node_name.empty() && plugin ? plugin->default_node_name : request.node_name);
  if (std::any_of(loaded_.begin(), loaded_.end(), [&](const Loaded& l) { return l.full_name == full; }) ||
      full == name()) {
    throw std::runtime_error("a node named '" + full + "' is already in container '" + name() + "'");
  }
  Loaded entry;
  entry.node = construct_node(context().shared_from_this(), request);
  entry.full_name = entry.node->name();
  entry.plugin_name = request.plugin_name;
  if (request.activate) {
    for (const core::Transition t : {core::Transition::Configure, core::Transition::Activate}) {
      const core::TransitionResult r = entry.node->trigger(t);
      if (!r.succeeded()) {
        const std::string reason = "'" + entry.full_name + "' loaded but " + std::string(core::label(t)) +
                                   " failed: " + r.reason + "; unloaded again";
        shut_down(entry);
        throw std::runtime_error(reason);
      }
    }
  }
  entry.unique_id = next_id_++;
  log().info("loaded " + entry.full_name + " (" + entry.plugin_name + ", id " + std::to_string(entry.unique_id) +
             "), state " + std::string(core::label(entry.node->state())));
  loaded_.push_back(std::move(entry));
  return loaded_.back();
}

void ComponentContainer::unload(std::uint64_t unique_id) {
  const auto it = std::find_if(loaded_.begin(), loaded_.end(), [&](const Loaded& l) { return l.unique_id == unique_id; });
  if (it == loaded_.end()) {
    throw std::runtime_error("no node with unique id " + std::to_string(unique_id) + " in container '" + name() + "'");
  }
  Loaded entry = std::move(*it);
  loaded_.erase(it);
  shut_down(entry);
  log().info("unloaded " + entry.full_name + " (id " + std::to_string(unique_id) + ")");
}

void ComponentContainer::unload_all() {
  stop();  // no load/unload request runs while (or after) the nodes go
  while (!loaded_.empty()) {
    Loaded entry = std::move(loaded_.back());
    loaded_.pop_back();
    shut_down(entry);
    log().info("unloaded " + entry.full_name);
  }
}

void ComponentContainer::shut_down(Loaded& entry) {
  if (!entry.node) return;
  const core::State state = entry.node->state();
  if (state != core::State::Finalized) {
    if (const auto shutdown = core::transition_from_label("shutdown", state)) {
      const core::TransitionResult r = entry.node->trigger(*shutdown);
      if (!r.succeeded()) log().warn(entry.full_name + ": shutdown failed: " + r.reason);
    }
  }
  entry.node.reset();  // make_node's deleter: executor stopped, then the node destroyed
}

}  // namespace ddc::container
