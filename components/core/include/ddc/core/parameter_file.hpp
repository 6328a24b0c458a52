#pragma once
/// @file
/// ROS 2-format parameter files and `--ros-args` parameter arguments.
///
/// File format (as `ros2 run ... --ros-args --params-file f.yaml`):
/// @code
/// /**:                       # every node
///   ros__parameters:
///     use_sim_time: false
/// controller:                # or /controller: this node only; wins over /**
///   ros__parameters:
///     pid:
///       kp: 0.5              # → parameter "pid.kp"
/// @endcode

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/core/parameters.hpp"

namespace ddc::core {

/// Malformed parameter file or argument; the message starts with "path:line:col: " (file) or
/// names the argument ("--param ...").
class ParameterFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The overrides in @p path for node @p node_name (with or without a leading '/'): the `/**`
/// entries first, then the node's own, so that ParameterStore's last-wins rule gives the node
/// key precedence. Sources are "path:line". Every top-level entry is checked, including those
/// of other nodes. @throws ParameterFileError for unreadable or malformed YAML, a node entry
/// without `ros__parameters` (or with other keys), a null value, a mixed-type or nested array.
std::vector<ParameterOverride> load_parameter_file(const std::string& path, std::string_view node_name);

/// As load_parameter_file(), for the file's contents @p text already in memory (what
/// load_parameter_file() does after reading the file); @p path only names the text in sources
/// and messages. @throws ParameterFileError for malformed YAML or content, as above.
std::vector<ParameterOverride> parse_parameter_text(std::string_view text, const std::string& path,
                                                    std::string_view node_name);

/// Result of parse_parameter_args().
struct ParsedArguments {
  /// Values of every `--params-file FILE` (in order), then every `-p/--param name:=value` (in
  /// order): command line wins over files.
  std::vector<ParameterOverride> overrides;
  /// argv without the consumed arguments and the `--ros-args` / closing `--` markers
  /// (argv[0] kept).
  std::vector<std::string> remaining;
};

/// Extracts `--param name:=value`, `-p name:=value` (also `node:name:=value`, applied only
/// when node matches @p node_name) and `--params-file FILE`, as `ros2 run --ros-args` does.
/// They are recognised with or without a preceding `--ros-args`. Values are typed by
/// parse_yaml_value(). @throws ParameterFileError for a missing or malformed argument, or
/// from load_parameter_file().
ParsedArguments parse_parameter_args(int argc, const char* const* argv, std::string_view node_name);

/// Types a YAML scalar or flow sequence as ROS 2 does: true/false (also yes/no/on/off and
/// their capitalisations), integers, doubles (also .inf/.nan), otherwise a string; quoted
/// scalars are strings; `[a, b]` is a homogeneous array. @throws ParameterFileError for
/// null/empty text, maps, nested or mixed-type arrays.
ParameterValue parse_yaml_value(std::string_view text);

}  // namespace ddc::core
