#include "ddc/launch/parser.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "ddc/core/parameter_file.hpp"
#include "ddc/launch/substitution.hpp"

extern char** environ;

namespace ddc::launch {

std::string SourceLocation::text() const {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::string_view to_string(ProcessKind kind) {
  switch (kind) {
    case ProcessKind::Node: return "node";
    case ProcessKind::Executable: return "executable";
    case ProcessKind::Container: return "node_container";
  }
  return "?";
}

std::string_view to_string(Output output) {
  switch (output) {
    case Output::Log: return "log";
    case Output::Screen: return "screen";
    case Output::Both: return "both";
  }
  return "?";
}

std::map<std::string, std::string> current_environment() {
  std::map<std::string, std::string> env;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::size_t eq = entry.find('=');
    if (eq != std::string::npos) env[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  return env;
}

std::vector<std::string> split_command(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\'' || c == '"') {
      const std::size_t close = text.find(c, i + 1);
      if (close == std::string::npos) throw std::invalid_argument("unterminated quote in '" + text + "'");
      word += text.substr(i + 1, close - i - 1);
      in_word = true;
      i = close;
    } else if (std::isspace(static_cast<unsigned char>(c)) != 0) {
      if (in_word) words.push_back(std::move(word));
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(std::move(word));
  return words;
}

std::pair<std::string, std::string> parse_launch_argument(const std::string& text) {
  const std::size_t sep = text.find(":=");
  if (sep == std::string::npos || sep == 0) {
    throw LaunchError("bad launch argument '" + text + "': expected name:=value");
  }
  return {text.substr(0, sep), text.substr(sep + 2)};
}

namespace {

// A ROS name segment, as rcl validates node names and namespace tokens.
bool is_name_segment(std::string_view s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) != 0 || s[0] == '_')) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; });
}

std::string strip_slashes(std::string s) {
  while (!s.empty() && s.front() == '/') s.erase(s.begin());
  while (!s.empty() && s.back() == '/') s.pop_back();
  return s;
}

std::string join_namespace(const std::string& base, const std::string& ns) {
  if (!ns.empty() && ns.front() == '/') return strip_slashes(ns);  // absolute: replaces
  const std::string rel = strip_slashes(ns);
  if (base.empty()) return rel;
  if (rel.empty()) return base;
  return base + "/" + rel;
}

std::string absolute_path(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

/// Whether @p path names a regular file. A path the kernel refuses (too long, a component that is
/// not a directory, no permission) is "not a file" rather than a std::filesystem_error: the
/// launch file's author gets the parser's "not found" error naming where the path was written.
bool is_regular_file_no_throw(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += sep;
    out += item;
  }
  return out;
}

/// The contents of the launch file @p path. @throws LaunchError naming @p included_from (the
/// include's location) or else the file when it cannot be read.
std::string read_launch_file(const std::string& path, const std::string& included_from) {
  const std::string where = included_from.empty() ? path : included_from;
  std::error_code ignored;
  if (std::filesystem::is_directory(path, ignored)) {
    throw LaunchError(where + ": cannot read launch file '" + path + "': is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LaunchError(where + ": cannot read launch file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw LaunchError(where + ": cannot read launch file '" + path + "': read error");
  return text.str();
}

/// What the entities of one scope see and change. A scoped group or an include works on a copy.
struct Scope {
  std::map<std::string, std::string> variables;
  std::map<std::string, std::string> environment;
  std::map<std::string, std::string> environment_changes;
  std::string ros_namespace;  ///< "" or "a/b"
};

/// The file being parsed.
struct File {
  std::string path;     ///< as named (for messages)
  std::string dirname;  ///< absolute, for $(dirname)
  int depth = 0;
  std::set<std::string>* declared = nullptr;  ///< arg names declared in this file
};

constexpr int kMaxIncludeDepth = 32;

class Parser {
 public:
  Parser(const ParseOptions& options, LaunchDescription& out) : options_(options), out_(out) {}

  /// The arg names declared by every included file (valid on the command line too).
  const std::set<std::string>& declared_by_includes() const { return all_declared_; }

  void parse_file(const std::string& path, Scope& scope, int depth, std::set<std::string>& declared,
                  const std::string& included_from) {
    if (depth > kMaxIncludeDepth) {
      throw LaunchError(included_from + ": include depth above " + std::to_string(kMaxIncludeDepth) +
                        " (does '" + path + "' include itself?)");
    }
    parse_text(read_launch_file(path, included_from), path, scope, depth, declared);
  }

  /// Parses @p text, the contents of the launch file @p path (named in messages; its directory
  /// is $(dirname) and the base of relative includes).
  void parse_text(const std::string& text, const std::string& path, Scope& scope, int depth,
                  std::set<std::string>& declared) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw LaunchError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                        ": malformed YAML: " + e.msg);
    }
    File file{path, std::filesystem::path(absolute_path(path)).parent_path().string(), depth, &declared};
    if (!root.IsMap() || root.size() != 1 || !root["launch"]) {
      fail(file, root, "a launch file is a map with the single key 'launch' (a list of entities)");
    }
    const YAML::Node entities = root["launch"];
    if (!entities.IsSequence()) fail(file, entities, "'launch' must be a list of entities");
    parse_entities(file, entities, scope);
  }

 private:
  [[noreturn]] static void fail(const File& file, const YAML::Node& node, const std::string& message) {
    throw LaunchError(location(file, node).text() + ": " + message);
  }

  static SourceLocation location(const File& file, const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    return SourceLocation{file.path, mark.line < 0 ? 1 : mark.line + 1, mark.column < 0 ? 1 : mark.column + 1};
  }

  // --- attribute access --------------------------------------------------------------------

  static void check_keys(const File& file, const YAML::Node& body, std::string_view entity,
                         std::initializer_list<std::string_view> allowed) {
    if (!body.IsMap()) fail(file, body, std::string(entity) + ": expected a map of attributes");
    for (auto it = body.begin(); it != body.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::vector<std::string> names(allowed.begin(), allowed.end());
        fail(file, it->first, "unknown key '" + key + "' in " + std::string(entity) + " (known: " + join(names, ", ") + ")");
      }
    }
  }

  std::string expand(const File& file, const YAML::Node& node, const Scope& scope) const {
    if (!node.IsScalar()) fail(file, node, "expected a string");
    const SubstitutionContext context{&scope.variables, &scope.environment, file.dirname};
    try {
      return substitute(node.Scalar(), context);
    } catch (const std::invalid_argument& e) {
      fail(file, node, e.what());
    }
  }

  std::optional<std::string> optional_string(const File& file, const YAML::Node& body, const char* key,
                                             const Scope& scope) const {
    const YAML::Node node = body[key];
    if (!node) return std::nullopt;
    if (!node.IsScalar()) fail(file, node, std::string("'") + key + "' must be a string");
    return expand(file, node, scope);
  }

  std::string required_string(const File& file, const YAML::Node& body, const char* key, std::string_view entity,
                              const Scope& scope) const {
    if (!body[key]) fail(file, body, std::string(entity) + ": missing required key '" + key + "'");
    return *optional_string(file, body, key, scope);
  }

  static bool parse_bool(const File& file, const YAML::Node& node, const std::string& text, std::string_view what) {
    std::string lower(text);
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    if (lower == "true" || lower == "1") return true;
    if (lower == "false" || lower == "0") return false;
    fail(file, node, std::string(what) + ": '" + text + "' is not a boolean (true, false, 1 or 0)");
  }

  bool optional_bool(const File& file, const YAML::Node& body, const char* key, const Scope& scope, bool fallback) const {
    const auto text = optional_string(file, body, key, scope);
    return text ? parse_bool(file, body[key], *text, key) : fallback;
  }

  /// False when the entity's `if` is false or its `unless` true.
  bool enabled(const File& file, const YAML::Node& body, const Scope& scope) const {
    if (!body.IsMap()) return true;
    if (body["if"] && !parse_bool(file, body["if"], expand(file, body["if"], scope), "if")) return false;
    if (body["unless"] && parse_bool(file, body["unless"], expand(file, body["unless"], scope), "unless")) return false;
    return true;
  }

  // --- entities ----------------------------------------------------------------------------

  void parse_entities(const File& file, const YAML::Node& list, Scope& scope) {
    if (!list.IsSequence()) fail(file, list, "expected a list of entities");
    for (const YAML::Node& entry : list) {
      if (!entry.IsMap() || entry.size() != 1) {
        fail(file, entry, "each entity is a map with one key: its type (node, arg, group, ...)");
      }
      const auto it = entry.begin();
      const std::string type = it->first.Scalar();
      const YAML::Node body = it->second;
      if (type == "arg") {
        check_keys(file, body, type, {"name", "default", "description", "if", "unless"});
        if (enabled(file, body, scope)) parse_arg(file, body, scope);
      } else if (type == "let") {
        check_keys(file, body, type, {"name", "value", "if", "unless"});
        if (enabled(file, body, scope)) {
          const std::string name = required_string(file, body, "name", type, scope);
          scope.variables[name] = required_string(file, body, "value", type, scope);
        }
      } else if (type == "set_env") {
        check_keys(file, body, type, {"name", "value", "if", "unless"});
        if (enabled(file, body, scope)) {
          const std::string name = required_string(file, body, "name", type, scope);
          const std::string value = required_string(file, body, "value", type, scope);
          scope.environment[name] = value;
          scope.environment_changes[name] = value;
        }
      } else if (type == "push-ros-namespace" || type == "push_ros_namespace") {
        check_keys(file, body, type, {"namespace", "if", "unless"});
        if (enabled(file, body, scope)) {
          const std::string ns = required_string(file, body, "namespace", type, scope);
          check_namespace(file, body["namespace"], ns);
          scope.ros_namespace = join_namespace(scope.ros_namespace, ns);
        }
      } else if (type == "node") {
        check_keys(file, body, type, {"pkg", "exec", "name", "namespace", "param", "env", "args", "respawn",
                                      "respawn_delay", "output", "if", "unless"});
        if (enabled(file, body, scope)) parse_node(file, body, scope);
      } else if (type == "executable") {
        check_keys(file, body, type, {"cmd", "name", "args", "cwd", "env", "output", "respawn", "respawn_delay",
                                      "if", "unless"});
        if (enabled(file, body, scope)) parse_executable(file, body, scope);
      } else if (type == "node_container") {
        check_keys(file, body, type, {"pkg", "exec", "name", "namespace", "env", "args", "output", "respawn",
                                      "respawn_delay", "composable_node", "if", "unless"});
        if (enabled(file, body, scope)) parse_container(file, body, scope);
      } else if (type == "group") {
        parse_group(file, body, scope);
      } else if (type == "include") {
        check_keys(file, body, type, {"file", "arg", "if", "unless"});
        if (enabled(file, body, scope)) parse_include(file, body, scope);
      } else {
        fail(file, it->first, "unknown entity '" + type +
                                  "' (known: arg, let, set_env, node, executable, group, include, node_container, "
                                  "push-ros-namespace)");
      }
    }
  }

  void parse_arg(const File& file, const YAML::Node& body, Scope& scope) {
    LaunchArgument arg;
    arg.name = required_string(file, body, "name", "arg", scope);
    if (body["default"]) {
      if (!body["default"].IsScalar()) fail(file, body["default"], "arg '" + arg.name + "': default must be a string");
      arg.default_value = body["default"].Scalar();
    }
    if (const auto d = optional_string(file, body, "description", scope)) arg.description = *d;
    file.declared->insert(arg.name);
    // As DeclareLaunchArgument: a value given from outside (command line, include) wins.
    if (const auto it = scope.variables.find(arg.name); it != scope.variables.end()) {
      arg.value = it->second;
    } else if (arg.default_value) {
      arg.value = expand(file, body["default"], scope);
      scope.variables[arg.name] = arg.value;
    } else {
      fail(file, body, "arg '" + arg.name + "' has no default and was not given (" + arg.name + ":=VALUE)");
    }
    if (file.depth == 0) out_.arguments.push_back(std::move(arg));
  }

  void parse_group(const File& file, const YAML::Node& body, Scope& scope) {
    YAML::Node children;
    bool scoped = true;
    if (body.IsSequence()) {
      children = body;  // `group: [entities]`
    } else {
      check_keys(file, body, "group", {"scoped", "forwarding", "children", "if", "unless"});
      if (!enabled(file, body, scope)) return;
      scoped = optional_bool(file, body, "scoped", scope, true);
      if (body["forwarding"] && !optional_bool(file, body, "forwarding", scope, true)) {
        fail(file, body["forwarding"], "group: forwarding false is not supported");
      }
      children = body["children"];
      if (!children) fail(file, body, "group: missing required key 'children' (or write the group as a list)");
    }
    if (scoped) {
      Scope inner = scope;
      parse_entities(file, children, inner);
    } else {
      parse_entities(file, children, scope);
    }
  }

  void parse_include(const File& file, const YAML::Node& body, Scope& scope) {
    const std::string path = required_string(file, body, "file", "include", scope);
    if (!is_regular_file_no_throw(path)) fail(file, body["file"], "included file '" + path + "' not found");
    // Scoped, as a group around the include: what the included file sets stays inside it, and
    // it sees the including scope's configurations (as ROS 2's launch configurations).
    Scope inner = scope;
    std::vector<std::pair<std::string, YAML::Node>> given;
    if (const YAML::Node args = body["arg"]) {
      if (!args.IsSequence()) fail(file, args, "include: 'arg' must be a list of {name, value}");
      for (const YAML::Node& a : args) {
        check_keys(file, a, "include arg", {"name", "value"});
        const std::string name = required_string(file, a, "name", "include arg", scope);
        inner.variables[name] = required_string(file, a, "value", "include arg", scope);
        given.emplace_back(name, a);
      }
    }
    std::set<std::string> declared;
    parse_file(path, inner, file.depth + 1, declared, location(file, body["file"]).text());
    for (const auto& [name, node] : given) {
      if (declared.count(name) == 0) {
        fail(file, node, "include '" + path + "' declares no arg '" + name + "'");
      }
    }
    all_declared_.insert(declared.begin(), declared.end());
  }

  static void check_namespace(const File& file, const YAML::Node& node, const std::string& ns) {
    const std::string stripped = strip_slashes(ns);
    if (stripped.empty()) return;
    std::size_t start = 0;
    for (;;) {
      const std::size_t slash = stripped.find('/', start);
      const std::string_view segment = std::string_view(stripped).substr(start, slash - start);
      if (!is_name_segment(segment)) {
        fail(file, node, "bad namespace '" + ns + "': each segment is [A-Za-z_][A-Za-z0-9_]*");
      }
      if (slash == std::string::npos) break;
      start = slash + 1;
    }
  }

  /// `namespace` and `name` of a node or container → (namespace, name, full name).
  std::tuple<std::string, std::string, std::string> node_name(const File& file, const YAML::Node& body,
                                                              const Scope& scope, std::string_view entity) const {
    const std::string name = optional_string(file, body, "name", scope).value_or("");
    if (!name.empty() && !is_name_segment(name)) {
      fail(file, body["name"], std::string(entity) + ": bad name '" + name + "': [A-Za-z_][A-Za-z0-9_]*");
    }
    std::string ns = scope.ros_namespace;
    if (const auto given = optional_string(file, body, "namespace", scope)) {
      check_namespace(file, body["namespace"], *given);
      ns = join_namespace(scope.ros_namespace, *given);
    }
    if (name.empty() && !ns.empty()) {
      fail(file, body, std::string(entity) + " in namespace '" + ns + "' needs a name");
    }
    return {ns, name, ns.empty() ? name : (name.empty() ? std::string() : ns + "/" + name)};
  }

  std::string resolve_exec(const File& file, const YAML::Node& node, const std::string& exec) const {
    const auto path = options_.resolver.resolve(exec);
    if (!path) fail(file, node, "unknown executable '" + exec + "': " + options_.resolver.explain_missing(exec));
    return *path;
  }

  NodeParameters parse_params(const File& file, const YAML::Node& list, const Scope& scope) const {
    NodeParameters params;
    if (!list.IsSequence()) fail(file, list, "'param' must be a list of {from: FILE} or {name, value}");
    for (const YAML::Node& p : list) {
      if (p.IsMap() && p["from"]) {
        check_keys(file, p, "param", {"from"});
        const std::string path = expand(file, p["from"], scope);
        if (!is_regular_file_no_throw(path)) fail(file, p["from"], "parameter file '" + path + "' not found");
        params.files.push_back(absolute_path(path));
        continue;
      }
      check_keys(file, p, "param", {"name", "value"});
      ParameterValueText value;
      value.name = required_string(file, p, "name", "param", scope);
      value.where = location(file, p);
      const YAML::Node v = p["value"];
      if (!v) fail(file, p, "param '" + value.name + "': missing required key 'value'");
      if (v.IsScalar()) {
        value.value = expand(file, v, scope);
        if (value.value.empty()) fail(file, v, "param '" + value.name + "': empty value");
      } else if (v.IsSequence()) {
        std::vector<std::string> items;
        for (const YAML::Node& item : v) items.push_back(expand(file, item, scope));
        value.value = "[" + join(items, ", ") + "]";
      } else {
        fail(file, v, "param '" + value.name + "': the value must be a scalar or a list");
      }
      try {
        (void)core::parse_yaml_value(value.value);  // the node types it the same way
      } catch (const std::exception& e) {
        fail(file, v, "param '" + value.name + "': " + e.what());
      }
      params.values.push_back(std::move(value));
    }
    return params;
  }

  /// `env`, `args`, `output`, `respawn`, `respawn_delay`: common to node, executable, container.
  void parse_process_common(const File& file, const YAML::Node& body, const Scope& scope, Process& process) const {
    process.environment = scope.environment;
    process.environment_changes = scope.environment_changes;
    if (const YAML::Node env = body["env"]) {
      if (!env.IsSequence()) fail(file, env, "'env' must be a list of {name, value}");
      for (const YAML::Node& e : env) {
        check_keys(file, e, "env", {"name", "value"});
        const std::string name = required_string(file, e, "name", "env", scope);
        const std::string value = required_string(file, e, "value", "env", scope);
        process.environment[name] = value;
        process.environment_changes[name] = value;
      }
    }
    if (const auto args = optional_string(file, body, "args", scope)) {
      try {
        process.extra_arguments = split_command(*args);
      } catch (const std::invalid_argument& e) {
        fail(file, body["args"], e.what());
      }
    }
    if (const auto output = optional_string(file, body, "output", scope)) {
      if (*output == "screen") {
        process.output = Output::Screen;
      } else if (*output == "log") {
        process.output = Output::Log;
      } else if (*output == "both") {
        process.output = Output::Both;
      } else {
        fail(file, body["output"], "output '" + *output + "': must be screen, log or both");
      }
    }
    process.respawn = optional_bool(file, body, "respawn", scope, false);
    if (const auto delay = optional_string(file, body, "respawn_delay", scope)) {
      char* end = nullptr;
      errno = 0;
      const double value = std::strtod(delay->c_str(), &end);
      if (delay->empty() || end != delay->c_str() + delay->size() || errno != 0 || !(value >= 0.0) || value > 3600.0) {
        fail(file, body["respawn_delay"], "respawn_delay '" + *delay + "': must be a number of seconds in [0, 3600]");
      }
      process.respawn_delay_s = value;
    }
    process.where = location(file, body);
  }

  void parse_node(const File& file, const YAML::Node& body, const Scope& scope) {
    Process process;
    process.kind = ProcessKind::Node;
    process.exec = required_string(file, body, "exec", "node", scope);
    process.path = resolve_exec(file, body["exec"], process.exec);
    const auto [ns, name, full] = node_name(file, body, scope, "node");
    process.full_node_name = full;
    process.label = full.empty() ? std::filesystem::path(process.exec).filename().string() : full;
    if (const YAML::Node params = body["param"]) process.parameters = parse_params(file, params, scope);
    parse_process_common(file, body, scope, process);
    const bool has_node_names = std::any_of(process.parameters.values.begin(), process.parameters.values.end(),
                                            [](const ParameterValueText& p) { return p.name == "node_names"; });
    process.lifecycle_driven = !(has_node_names || std::filesystem::path(process.path).filename() == "lifecycle_manager");
    process.argv = {process.path};
    if (!full.empty()) process.argv.insert(process.argv.end(), {"--name", full});
    for (const std::string& f : process.parameters.files) process.argv.insert(process.argv.end(), {"--params-file", f});
    for (const ParameterValueText& p : process.parameters.values) {
      process.argv.insert(process.argv.end(), {"-p", p.name + ":=" + p.value});
    }
    process.argv.insert(process.argv.end(), process.extra_arguments.begin(), process.extra_arguments.end());
    add(file, body, std::move(process));
  }

  void parse_executable(const File& file, const YAML::Node& body, const Scope& scope) {
    Process process;
    process.kind = ProcessKind::Executable;
    const std::string cmd = required_string(file, body, "cmd", "executable", scope);
    std::vector<std::string> words;
    try {
      words = split_command(cmd);
    } catch (const std::invalid_argument& e) {
      fail(file, body["cmd"], e.what());
    }
    if (words.empty()) fail(file, body["cmd"], "executable: empty cmd");
    process.exec = words[0];
    process.path = resolve_exec(file, body["cmd"], process.exec);
    parse_process_common(file, body, scope, process);
    const auto name = optional_string(file, body, "name", scope);
    process.label = name ? *name : std::filesystem::path(process.exec).filename().string();
    if (process.label.empty() || process.label.find('/') != std::string::npos) {
      fail(file, body["name"] ? body["name"] : body, "executable: bad name '" + process.label + "'");
    }
    if (const auto cwd = optional_string(file, body, "cwd", scope)) {
      std::error_code ec;  // a name too long or unreadable is "not a directory", not an exception
      if (!std::filesystem::is_directory(*cwd, ec)) fail(file, body["cwd"], "cwd '" + *cwd + "' is not a directory");
      process.working_directory = absolute_path(*cwd);
    }
    process.argv = words;
    process.argv[0] = process.path;
    process.argv.insert(process.argv.end(), process.extra_arguments.begin(), process.extra_arguments.end());
    add(file, body, std::move(process));
  }

  void parse_container(const File& file, const YAML::Node& body, const Scope& scope) {
    Process process;
    process.kind = ProcessKind::Container;
    process.exec = required_string(file, body, "exec", "node_container", scope);
    process.path = resolve_exec(file, body["exec"], process.exec);
    const auto [ns, name, full] = node_name(file, body, scope, "node_container");
    if (name.empty()) fail(file, body, "node_container: missing required key 'name'");
    process.full_node_name = full;
    process.label = full;
    parse_process_common(file, body, scope, process);
    process.lifecycle_driven = false;
    process.argv = {process.path, "--name", full};
    process.argv.insert(process.argv.end(), process.extra_arguments.begin(), process.extra_arguments.end());

    const std::vector<std::string>* plugins = nullptr;
    if (options_.list_plugins) {
      auto it = plugins_.find(process.path);
      if (it == plugins_.end()) {
        try {
          it = plugins_.emplace(process.path, options_.list_plugins(process.path)).first;
        } catch (const std::exception& e) {
          fail(file, body["exec"], "cannot list the plugins of '" + process.path + "': " + e.what());
        }
      }
      plugins = &it->second;
    }
    if (const YAML::Node list = body["composable_node"]) {
      if (!list.IsSequence()) fail(file, list, "'composable_node' must be a list");
      for (const YAML::Node& c : list) {
        check_keys(file, c, "composable_node", {"pkg", "plugin", "name", "namespace", "param", "if", "unless"});
        if (!enabled(file, c, scope)) continue;
        ComposableNode node;
        node.plugin = required_string(file, c, "plugin", "composable_node", scope);
        if (plugins != nullptr && std::find(plugins->begin(), plugins->end(), node.plugin) == plugins->end()) {
          fail(file, c["plugin"], "unknown plugin '" + node.plugin + "' (" + process.exec + " has: " + join(*plugins, ", ") + ")");
        }
        Scope inner = scope;
        inner.ros_namespace = ns;  // composable nodes live in the container's namespace
        const auto [cns, cname, cfull] = node_name(file, c, inner, "composable_node");
        node.name = cname;
        node.node_namespace = cns;
        node.full_name = cfull;
        if (const YAML::Node params = c["param"]) node.parameters = parse_params(file, params, scope);
        node.where = location(file, c);
        process.composable_nodes.push_back(std::move(node));
      }
    }
    add(file, body, std::move(process));
  }

  void add(const File& file, const YAML::Node& body, Process process) {
    auto check = [&](const std::string& label) {
      if (label.empty()) return;
      const auto [it, inserted] = labels_.emplace(label, process.where.text());
      if (!inserted) fail(file, body, "duplicate name '" + label + "' (first at " + it->second + ")");
    };
    check(process.label);
    for (const ComposableNode& c : process.composable_nodes) check(c.full_name);
    out_.processes.push_back(std::move(process));
  }

  const ParseOptions& options_;
  LaunchDescription& out_;
  std::map<std::string, std::vector<std::string>> plugins_;  ///< per container executable
  std::map<std::string, std::string> labels_;                 ///< label → where first defined
  std::set<std::string> all_declared_;
};

}  // namespace

LaunchDescription parse_launch_file(const std::string& path, const ParseOptions& options) {
  return parse_launch_text(read_launch_file(path, ""), path, options);
}

LaunchDescription parse_launch_text(const std::string& text, const std::string& path, const ParseOptions& options) {
  LaunchDescription description;
  description.file = absolute_path(path);
  Parser parser(options, description);
  Scope scope;
  scope.environment = options.environment.empty() ? current_environment() : options.environment;
  std::set<std::string> given;
  for (const auto& [name, value] : options.arguments) {
    scope.variables[name] = value;
    given.insert(name);
  }
  std::set<std::string> declared;
  parser.parse_text(text, path, scope, 0, declared);
  declared.insert(parser.declared_by_includes().begin(), parser.declared_by_includes().end());
  for (const std::string& name : given) {
    if (declared.count(name) == 0) {
      throw LaunchError(path + ": unknown launch argument '" + name + "' (declared: " +
                        join(std::vector<std::string>(declared.begin(), declared.end()), ", ") + ")");
    }
  }
  return description;
}

}  // namespace ddc::launch
