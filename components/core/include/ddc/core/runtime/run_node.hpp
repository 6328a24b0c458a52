#pragma once
/// @file
/// A component's whole main(): `return ddc::core::run_node<MyNode>(argc, argv, "my_node");`
///
/// Command line: `--name NAME` (node name, default the given one), `--params-file FILE`,
/// `--param name:=value` / `-p name:=value` (also after `--ros-args`), `--activate` (configure and
/// activate at start instead of waiting for a lifecycle request), `--check-params` (construct
/// the node on an isolated participant — shared memory only, domain kCheckParamsDomainId —,
/// check every parameter file and value against what it declares, print nothing and exit 0 when
/// all are right, else print the errors (each naming its file:line or --param) and exit 1; the
/// node is never configured: `ddc_launch --dry-run` runs this), `--help`.
/// Runs until SIGINT or SIGTERM, then shuts the node down through its lifecycle and destroys the
/// node before the DDS participant. Exit code 0 after a clean shutdown, 1 when the node could
/// not be created (bad parameter file or value: the message names it) or failed to start,
/// 2 for a bad command line.

#include <functional>
#include <memory>
#include <string_view>

#include "ddc/core/runtime/node.hpp"

namespace ddc::core {

/// Domain of the `--check-params` participant: one no launch file or test uses.
inline constexpr int kCheckParamsDomainId = 231;

using NodeFactory = std::function<std::shared_ptr<Node>(std::shared_ptr<Context>, NodeOptions)>;

/// The implementation of run_node(), for any factory.
int run_node_main(int argc, char** argv, std::string_view default_name, const NodeFactory& factory);

template <class NodeT>
int run_node(int argc, char** argv, std::string_view default_name) {
  return run_node_main(argc, argv, default_name, [](std::shared_ptr<Context> context, NodeOptions options) {
    return std::static_pointer_cast<Node>(make_node<NodeT>(std::move(context), std::move(options)));
  });
}

}  // namespace ddc::core
