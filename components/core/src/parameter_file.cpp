#include "ddc/core/parameter_file.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>

namespace ddc::core {
namespace {

constexpr std::string_view kAllNodes = "/**";
constexpr std::string_view kParametersKey = "ros__parameters";
constexpr std::string_view kCommandLineSource = "--param";

/// A value that cannot become a parameter, with where in the YAML text it is.
struct ValueError {
  std::string message;
  YAML::Mark mark;
};

bool has_mark(const YAML::Mark& mark) {
  return mark.line >= 0 && mark.column >= 0;
}

std::optional<bool> as_bool(const std::string& text) {
  static constexpr std::array<std::string_view, 9> kTrue = {"true", "True", "TRUE", "yes", "Yes",
                                                            "YES",  "on",   "On",   "ON"};
  static constexpr std::array<std::string_view, 9> kFalse = {"false", "False", "FALSE", "no", "No",
                                                             "NO",    "off",   "Off",   "OFF"};
  for (const auto word : kTrue) {
    if (text == word) return true;
  }
  for (const auto word : kFalse) {
    if (text == word) return false;
  }
  return std::nullopt;
}

std::optional<std::int64_t> as_integer(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  std::int64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end) return std::nullopt;
  return value;
}

std::optional<double> as_double(std::string_view text) {
  // YAML spellings of the special values; from_chars knows "inf"/"nan" but not these.
  static constexpr std::array<std::string_view, 3> kInf = {".inf", ".Inf", ".INF"};
  static constexpr std::array<std::string_view, 3> kNan = {".nan", ".NaN", ".NAN"};
  bool negative = false;
  std::string_view magnitude = text;
  if (!magnitude.empty() && (magnitude.front() == '+' || magnitude.front() == '-')) {
    negative = magnitude.front() == '-';
    magnitude.remove_prefix(1);
  }
  for (const auto word : kInf) {
    if (magnitude == word)
      return negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  for (const auto word : kNan) {
    if (text == word) return std::numeric_limits<double>::quiet_NaN();
  }
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end) return std::nullopt;
  return value;
}

/// Types one scalar as rcl_yaml_param_parser does: quoted → string; else bool, integer,
/// double, string — the first that parses the whole text.
ParameterValue scalar_value(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  // "!" marks a quoted (or block) scalar; "!!str" is YAML's explicit string tag.
  if (node.Tag() == "!" || node.Tag() == "tag:yaml.org,2002:str") return text;
  if (const auto b = as_bool(text)) return *b;
  if (const auto i = as_integer(text)) return *i;
  if (const auto d = as_double(text)) return *d;
  return text;
}

template <class T>
ParameterValue homogeneous_array(const std::vector<ParameterValue>& elements) {
  std::vector<T> out;
  out.reserve(elements.size());
  for (const auto& element : elements) out.push_back(std::get<T>(element));
  return out;
}

ParameterValue node_value(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return scalar_value(node);
    case YAML::NodeType::Sequence: break;
    case YAML::NodeType::Map: throw ValueError{"a map is not a parameter value", node.Mark()};
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: throw ValueError{"null value: give the parameter a value", node.Mark()};
  }
  std::vector<ParameterValue> elements;
  elements.reserve(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    const YAML::Node element = node[i];
    if (!element.IsScalar()) {
      throw ValueError{"array element " + std::to_string(i) + " is not a scalar (arrays must be flat)",
                       element.Mark()};
    }
    elements.push_back(scalar_value(element));
    if (type_of(elements[i]) != type_of(elements.front())) {
      throw ValueError{"mixed-type array: element 0 is " + std::string(type_name(type_of(elements.front()))) +
                           ", element " + std::to_string(i) + " is " +
                           std::string(type_name(type_of(elements[i]))) + " '" + element.Scalar() + "'",
                       element.Mark()};
    }
  }
  if (elements.empty()) return std::vector<std::string>{};  // fits any array type
  switch (type_of(elements.front())) {
    case ParameterType::Bool: return homogeneous_array<bool>(elements);
    case ParameterType::Integer: return homogeneous_array<std::int64_t>(elements);
    case ParameterType::Double: return homogeneous_array<double>(elements);
    default: return homogeneous_array<std::string>(elements);
  }
}

/// "path:line:col: message" with 1-based line and column.
[[noreturn]] void throw_at(const std::string& path, const YAML::Mark& mark, const std::string& message) {
  if (!has_mark(mark)) throw ParameterFileError(path + ": " + message);
  throw ParameterFileError(path + ":" + std::to_string(mark.line + 1) + ":" +
                           std::to_string(mark.column + 1) + ": " + message);
}

std::string without_leading_slash(std::string_view name) {
  if (!name.empty() && name.front() == '/') name.remove_prefix(1);
  return std::string(name);
}

/// Appends the parameters of @p map (nested maps flattened with dots) to @p out.
void flatten(const std::string& path, const YAML::Node& map, const std::string& prefix,
             std::vector<ParameterOverride>& out) {
  for (const auto& item : map) {
    const YAML::Node& key = item.first;
    const YAML::Node& value = item.second;
    if (!key.IsScalar() || key.Scalar().empty())
      throw_at(path, key.Mark(), "parameter names must be non-empty text");
    const std::string name = prefix.empty() ? key.Scalar() : prefix + "." + key.Scalar();
    if (value.IsMap()) {
      flatten(path, value, name, out);
      continue;
    }
    try {
      out.push_back({{name, node_value(value)}, path + ":" + std::to_string(key.Mark().line + 1)});
    } catch (const ValueError& e) {
      // A null value has no text of its own; yaml-cpp marks it where the next token starts.
      const bool use_key = value.IsNull() || !has_mark(e.mark);
      throw_at(path, use_key ? key.Mark() : e.mark, name + ": " + e.message);
    }
  }
}

ParameterOverride parse_assignment(std::string_view argument, std::string_view node_name, bool& applies) {
  const std::size_t assign = argument.find(":=");
  if (assign == std::string_view::npos || assign == 0) {
    throw ParameterFileError("--param \"" + std::string(argument) + "\": expected name:=value");
  }
  std::string_view name = argument.substr(0, assign);
  const std::string_view text = argument.substr(assign + 2);
  applies = true;
  if (const std::size_t colon = name.find(':'); colon != std::string_view::npos) {
    applies = without_leading_slash(name.substr(0, colon)) == without_leading_slash(node_name);
    name = name.substr(colon + 1);
  }
  if (name.empty())
    throw ParameterFileError("--param \"" + std::string(argument) + "\": empty parameter name");
  try {
    return {{std::string(name), parse_yaml_value(text)}, std::string(kCommandLineSource)};
  } catch (const ParameterFileError& e) {
    throw ParameterFileError("--param " + std::string(argument) + ": " + e.what());
  }
}

}  // namespace

ParameterValue parse_yaml_value(std::string_view text) {
  YAML::Node node;
  try {
    node = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ParameterFileError("invalid YAML value \"" + std::string(text) + "\": " + e.msg);
  }
  try {
    return node_value(node);
  } catch (const ValueError& e) {
    throw ParameterFileError("\"" + std::string(text) + "\": " + e.message);
  }
}

std::vector<ParameterOverride> load_parameter_file(const std::string& path, std::string_view node_name) {
  // Checked first: reading a directory's stream fails in ways that name no reason.
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored)) {
    throw ParameterFileError(path + ": cannot read parameter file: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParameterFileError(path + ": cannot open parameter file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParameterFileError(path + ": cannot read parameter file: read error");
  return parse_parameter_text(text.str(), path, node_name);
}

std::vector<ParameterOverride> parse_parameter_text(std::string_view text, const std::string& path,
                                                    std::string_view node_name) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    throw_at(path, e.mark, e.msg);
  } catch (const std::exception& e) {  // any other failure of yaml-cpp while reading
    throw ParameterFileError(path + ": cannot read parameter file: " + e.what());
  }
  if (root.IsNull()) return {};
  if (!root.IsMap())
    throw_at(path, root.Mark(), "expected a map from node names (or /**) to ros__parameters");

  const std::string node = without_leading_slash(node_name);
  std::vector<ParameterOverride> for_all;
  std::vector<ParameterOverride> for_node;
  for (const auto& entry : root) {
    const YAML::Node& key = entry.first;
    const YAML::Node& body = entry.second;
    if (!key.IsScalar()) throw_at(path, key.Mark(), "node names must be text");
    const std::string& node_key = key.Scalar();
    if (!body.IsMap() || !body[std::string(kParametersKey)]) {
      throw_at(path, key.Mark(), "'" + node_key + "' has no ros__parameters");
    }
    for (const auto& child : body) {
      if (child.first.Scalar() != kParametersKey) {
        throw_at(path, child.first.Mark(),
                 "'" + node_key + "': unexpected key '" + child.first.Scalar() + "' beside ros__parameters");
      }
    }
    const YAML::Node parameters = body[std::string(kParametersKey)];
    if (!parameters.IsMap() && !parameters.IsNull()) {
      throw_at(path, parameters.Mark(), "'" + node_key + "': ros__parameters must be a map");
    }
    // Every entry is checked, so a mistake in another node's section is found here too.
    std::vector<ParameterOverride> values;
    if (parameters.IsMap()) flatten(path, parameters, {}, values);
    auto& target = node_key == kAllNodes ? for_all : for_node;
    if (node_key == kAllNodes || without_leading_slash(node_key) == node) {
      target.insert(target.end(), std::make_move_iterator(values.begin()),
                    std::make_move_iterator(values.end()));
    }
  }
  for_all.insert(for_all.end(), std::make_move_iterator(for_node.begin()),
                 std::make_move_iterator(for_node.end()));
  return for_all;
}

ParsedArguments parse_parameter_args(int argc, const char* const* argv, std::string_view node_name) {
  ParsedArguments parsed;
  std::vector<std::string> files;
  std::vector<ParameterOverride> assignments;
  bool in_ros_args = false;
  for (int i = 0; i < argc; ++i) {
    const std::string_view argument = argv[i];
    const auto next = [&](std::string_view option) -> std::string_view {
      if (i + 1 >= argc) throw ParameterFileError(std::string(option) + ": missing argument");
      return argv[++i];
    };
    if (i == 0) {
      parsed.remaining.emplace_back(argument);
    } else if (argument == "--ros-args") {
      in_ros_args = true;
    } else if (argument == "--" && in_ros_args) {
      in_ros_args = false;
    } else if (argument == "-p" || argument == "--param") {
      bool applies = false;
      ParameterOverride assignment = parse_assignment(next(argument), node_name, applies);
      if (applies) assignments.push_back(std::move(assignment));
    } else if (argument == "--params-file") {
      files.emplace_back(next(argument));
    } else {
      parsed.remaining.emplace_back(argument);
    }
  }
  for (const std::string& file : files) {
    auto values = load_parameter_file(file, node_name);
    parsed.overrides.insert(parsed.overrides.end(), std::make_move_iterator(values.begin()),
                            std::make_move_iterator(values.end()));
  }
  parsed.overrides.insert(parsed.overrides.end(), std::make_move_iterator(assignments.begin()),
                          std::make_move_iterator(assignments.end()));
  return parsed;
}

}  // namespace ddc::core
