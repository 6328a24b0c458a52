#pragma once
/// @file
/// ROS 2 YAML launch files → LaunchDescription, validated whole before anything runs.
///
/// Supported (launch / launch_ros YAML frontend subset): a top-level `launch:` list of
///  - `arg: {name, default, description}`, `let: {name, value}`, `set_env: {name, value}`
///  - `node: {pkg (ignored), exec, name, namespace, param: [{from: FILE} | {name, value}],
///           env: [{name, value}], args, respawn, respawn_delay, output}`
///  - `executable: {cmd, name, args, cwd, env, output, respawn, respawn_delay}`
///  - `group:` a list of entities, or `{scoped, children: [...]}`; inside it
///    `push-ros-namespace` / `push_ros_namespace: {namespace}`
///  - `include: {file, arg: [{name, value}]}`
///  - `node_container: {pkg, exec, name, namespace, env, args, output, respawn, respawn_delay,
///                      composable_node: [{pkg, plugin, name, namespace, param}]}`
///  - on every action `if:` / `unless:` (true/false/1/0, any case, after substitution).
/// Every string value takes substitutions (see substitution.hpp).

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ddc/launch/description.hpp"
#include "ddc/launch/exec_resolver.hpp"

namespace ddc::launch {

/// The plugin names a container executable can load, or an exception with the reason.
using PluginLister = std::function<std::vector<std::string>(const std::string& container_path)>;

struct ParseOptions {
  /// `name:=value` from the command line; each must name an `arg` of the top-level file
  /// (or of a file it includes).
  std::vector<std::pair<std::string, std::string>> arguments;
  ExecResolver resolver;
  /// Asked once per container executable; empty = plugins are not checked.
  PluginLister list_plugins;
  /// The environment the launch starts from (the launcher's).
  std::map<std::string, std::string> environment;
};

/// Parses and validates @p path. @throws LaunchError ("file:line:col: ...") for malformed
/// YAML, an unknown entity or key, a missing required key, a bad substitution or boolean, a
/// missing parameter or include file, an unknown executable or plugin, a duplicate process
/// label, an argument without a value, or an unknown command-line argument.
LaunchDescription parse_launch_file(const std::string& path, const ParseOptions& options);

/// As parse_launch_file(), for the file's contents @p text already in memory (what
/// parse_launch_file() does after reading the file). @p path names the text in messages and
/// locations; its directory is $(dirname) and the base of relative `include` / `from` paths,
/// which are read from disk. @throws LaunchError as parse_launch_file().
LaunchDescription parse_launch_text(const std::string& text, const std::string& path, const ParseOptions& options);

/// Splits `name:=value` (an argument on the launcher's command line). @throws LaunchError.
std::pair<std::string, std::string> parse_launch_argument(const std::string& text);

/// Splits a command string as a shell would for plain words and '…' / "…" quoting (no
/// expansion): `cmd -i 0 -l "a b"` → {cmd, -i, 0, -l, a b}. @throws std::invalid_argument for an
/// unterminated quote.
std::vector<std::string> split_command(const std::string& text);

/// The environment of this process as a map.
std::map<std::string, std::string> current_environment();

}  // namespace ddc::launch
