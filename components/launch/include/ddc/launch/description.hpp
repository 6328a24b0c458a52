#pragma once
/// @file
/// The plain description of a launch: what parse_launch_file() produces from a ROS 2 YAML
/// launch file and what the launcher executes. Everything in it is resolved — substitutions
/// expanded, conditions applied, executables and files found — so a description that exists
/// is one that can be started.

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ddc::launch {

/// Where an entity was written: file and 1-based line and column (from yaml-cpp's Mark).
struct SourceLocation {
  std::string file;
  int line = 0;
  int column = 0;
  /// "file:line:col"
  std::string text() const;
};

/// Anything wrong with a launch file or its command-line arguments. The message starts with
/// "file:line:col: " and names the entity, key, file or executable at fault.
class LaunchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// ROS 2's `output`: screen = every line on the launcher's stdout; log = the node's log file
/// only; both = both. The log file gets every line whatever this says.
enum class Output { Log, Screen, Both };

/// One `param: {name, value}` entry. The value is YAML text as the node's `-p name:=value`
/// takes it: a scalar ("true", "2.5", "abc") or a flow sequence ("[a, b]").
struct ParameterValueText {
  std::string name;
  std::string value;
  SourceLocation where;
};

/// A node's parameters, as run_node and load_node take them: every file in order, then every
/// name/value entry in order (name/value entries win over files whatever their order in the
/// launch file, as `--params-file` and `-p` do on a node's command line).
struct NodeParameters {
  std::vector<std::string> files;  ///< absolute paths, checked to exist
  std::vector<ParameterValueText> values;
};

/// A `composable_node` of a `node_container`, loaded through `<container>/_container/load_node`.
struct ComposableNode {
  std::string plugin;
  std::string name;            ///< "" = the plugin's default name
  std::string node_namespace;  ///< "" or "a/b" (no leading or trailing '/')
  std::string full_name;       ///< namespace/name, or the plugin name's last segment when unnamed
  NodeParameters parameters;
  SourceLocation where;
};

enum class ProcessKind {
  Node,        ///< `node`: a run_node executable, lifecycle-driven at shutdown
  Executable,  ///< `executable`: any program (e.g. the discovery server); SIGTERM at shutdown
  Container,   ///< `node_container`: a ddc_container hosting composable nodes
};

/// One process the launcher starts.
struct Process {
  ProcessKind kind = ProcessKind::Node;
  /// Unique label: the full node name for nodes and containers, the `name` (or the command's
  /// basename) for executables. Prefixes its output ("[name] ") and names its log file.
  std::string label;
  std::string exec;  ///< as written in the file (`exec`, or the first word of `cmd`)
  std::string path;  ///< resolved executable path
  /// The whole command line, argv[0] = path.
  std::vector<std::string> argv;
  /// The complete environment of the process (the launcher's, then set_env, then `env:`).
  std::map<std::string, std::string> environment;
  /// Only the variables the launch file set for this process (set_env and `env:`), for display.
  std::map<std::string, std::string> environment_changes;
  std::string working_directory;  ///< "" = the launcher's
  std::string full_node_name;     ///< Node, Container: namespace/name ("" when unnamed)
  NodeParameters parameters;      ///< Node only
  std::vector<std::string> extra_arguments;  ///< from `args`, already in argv
  /// Node only: true = driven down through its lifecycle services at shutdown; false for a
  /// lifecycle manager (exec `lifecycle_manager`, or a `node_names` parameter), which only gets
  /// SIGTERM: it manages the others and must not fight the launcher over their states.
  bool lifecycle_driven = true;
  bool respawn = false;
  double respawn_delay_s = 0.0;
  Output output = Output::Log;
  std::vector<ComposableNode> composable_nodes;  ///< Container only
  SourceLocation where;
};

/// A declared `arg`.
struct LaunchArgument {
  std::string name;
  std::optional<std::string> default_value;  ///< as written (unsubstituted)
  std::string description;
  std::string value;  ///< the value used
};

struct LaunchDescription {
  std::string file;  ///< the top-level file, absolute
  std::vector<LaunchArgument> arguments;  ///< of the top-level file, in order of declaration
  std::vector<Process> processes;         ///< in start order (file order)
};

std::string_view to_string(ProcessKind kind);
std::string_view to_string(Output output);

/// `exec` names → absolute paths; the launcher passes the table of the build tree's
/// executables generated at build time.
using ExecutableTable = std::map<std::string, std::string>;

}  // namespace ddc::launch
