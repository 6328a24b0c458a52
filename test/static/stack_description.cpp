#include "stack_description.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace ddc::test {

namespace {

std::string where(const std::filesystem::path& file, const YAML::Node& node) {
  return file.string() + ":" + std::to_string(node.Mark().line + 1);
}

/// "a", or "[a, b]" for a sequence of scalars: the same text for a launch file's YAML value and
/// for a `-p name:=value` value parsed as YAML (as the nodes parse it).
std::string canonical(const YAML::Node& value) {
  if (value.IsScalar()) return value.Scalar();
  if (value.IsSequence()) {
    std::string text = "[";
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (i > 0) text += ", ";
      text += canonical(value[i]);
    }
    return text + "]";
  }
  if (value.IsNull()) return "";
  throw std::runtime_error("a mapping as a parameter value is not supported here");
}

std::string normal_path(const std::string& path) {
  return std::filesystem::path(path).lexically_normal().generic_string();
}

class LaunchReader {
 public:
  LaunchReader(std::filesystem::path file, std::string dirname, const std::map<std::string, std::string>& args)
      : file_(std::move(file)), dirname_(std::move(dirname)), overrides_(args) {}

  StackDescription read() {
    const YAML::Node root = YAML::LoadFile(file_.string());
    if (!root["launch"] || !root["launch"].IsSequence()) throw std::runtime_error(file_.string() + ": no launch: list");
    for (const YAML::Node& entry : root["launch"]) read_entry(entry);
    return nodes_;
  }

 private:
  void read_entry(const YAML::Node& entry) {
    if (!entry.IsMap() || entry.size() != 1) throw error(entry, "expected one action per list entry");
    const std::string kind = entry.begin()->first.as<std::string>();
    const YAML::Node body = entry.begin()->second;
    if (body.IsMap() && !active(body)) return;  // if:/unless: on any action, as in ROS 2
    if (kind == "arg") {
      const std::string name = body["name"].as<std::string>();
      if (auto it = overrides_.find(name); it != overrides_.end()) {
        vars_[name] = it->second;
      } else if (body["default"]) {
        vars_[name] = substitute(body["default"].as<std::string>(), body);
      }
    } else if (kind == "let") {
      vars_[body["name"].as<std::string>()] = substitute(body["value"].as<std::string>(), body);
    } else if (kind == "set_env") {
      env_[body["name"].as<std::string>()] = substitute(body["value"].as<std::string>(), body);
    } else if (kind == "node") {
      read_node(body);
    } else if (kind == "include") {
      read_include(body);
    } else if (kind == "executable") {
      // A helper process (e.g. the discovery server behind an option), not a node of the stack;
      // the default arguments must not start one, or compose.yaml would have to say it.
      throw error(entry, "an active `executable` entry; this reader cannot compare it");
    } else {
      throw error(entry, "`" + kind + "` is not supported by this reader; extend it rather than skip it");
    }
  }

  /// `include: {file}`: the included file's entries in this scope (as an unscoped include; its
  /// args take their defaults or the reader's overrides). `arg:` on the include is not supported.
  void read_include(const YAML::Node& body) {
    if (!body.IsMap() || !body["file"]) throw error(body, "include needs file:");
    if (body["arg"]) throw error(body, "include with arg: is not supported by this reader; extend it");
    const std::filesystem::path named = substitute(body["file"].as<std::string>(), body);
    // $(dirname) is dirname_ (relative to the project root); the file is beside file_.
    const std::filesystem::path relative = named.lexically_relative(dirname_);
    const std::filesystem::path included =
        named.is_absolute() || relative.empty() || *relative.begin() == ".." ? named : file_.parent_path() / relative;
    const YAML::Node root = YAML::LoadFile(included.string());
    if (!root["launch"] || !root["launch"].IsSequence()) throw error(body, included.string() + ": no launch: list");
    const std::filesystem::path outer = file_;
    file_ = included;
    for (const YAML::Node& entry : root["launch"]) read_entry(entry);
    file_ = outer;
  }

  bool active(const YAML::Node& body) {
    const auto flag = [&](const char* key) {
      const std::string v = substitute(body[key].as<std::string>(), body);
      if (v != "true" && v != "false") throw error(body, std::string(key) + ": '" + v + "' is not true or false");
      return v == "true";
    };
    if (body["if"] && !flag("if")) return false;
    if (body["unless"] && flag("unless")) return false;
    return true;
  }

  void read_node(const YAML::Node& body) {
    NodeDescription node;
    node.exec = substitute(body["exec"].as<std::string>(), body);
    const std::string name = body["name"] ? substitute(body["name"].as<std::string>(), body) : node.exec;
    if (body["respawn"]) node.respawn = substitute(body["respawn"].as<std::string>(), body) == "true";
    node.env = env_;
    if (const YAML::Node params = body["param"]) {
      for (const YAML::Node& p : params) {
        if (p["from"]) {
          node.param_files.push_back(normal_path(substitute(p["from"].as<std::string>(), p)));
        } else if (p["name"] && p["value"]) {
          YAML::Node value = YAML::Clone(p["value"]);
          if (value.IsScalar()) value = YAML::Node(substitute(value.Scalar(), p));
          node.params[p["name"].as<std::string>()] = canonical(value);
        } else {
          throw error(p, "a param entry needs from: or name: and value:");
        }
      }
    }
    if (!nodes_.emplace(name, std::move(node)).second) throw error(body, "node '" + name + "' twice");
  }

  /// $(var NAME), $(dirname), $(env NAME [DEFAULT]) → their values; no nesting.
  std::string substitute(const std::string& text, const YAML::Node& at) {
    std::string out;
    std::size_t pos = 0;
    for (;;) {
      const std::size_t open = text.find("$(", pos);
      if (open == std::string::npos) return out + text.substr(pos);
      const std::size_t close = text.find(')', open);
      if (close == std::string::npos) throw error(at, "unterminated substitution in '" + text + "'");
      out += text.substr(pos, open - pos);
      std::istringstream words(text.substr(open + 2, close - open - 2));
      std::string kind, name, fallback;
      words >> kind >> name >> fallback;
      if (kind == "var") {
        const auto it = vars_.find(name);
        if (it == vars_.end()) throw error(at, "$(var " + name + "): not defined");
        out += it->second;
      } else if (kind == "dirname") {
        out += dirname_;
      } else if (kind == "env") {
        out += fallback;  // the default: the comparison must not depend on the caller's environment
      } else {
        throw error(at, "unknown substitution $(" + kind + " …)");
      }
      pos = close + 1;
    }
  }

  std::runtime_error error(const YAML::Node& at, const std::string& what) const {
    return std::runtime_error(where(file_, at) + ": " + what);
  }

  std::filesystem::path file_;
  std::string dirname_;
  std::map<std::string, std::string> overrides_;
  std::map<std::string, std::string> vars_;
  std::map<std::string, std::string> env_;
  StackDescription nodes_;
};

/// ${NAME:-default} and ${NAME-default} → default, $$ → $; ${NAME} without a default throws.
std::string interpolate_compose_defaults(const std::string& text, const std::filesystem::path& file) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '$') {
      out += text[i];
    } else if (i + 1 < text.size() && text[i + 1] == '$') {
      out += '$';
      ++i;
    } else if (i + 1 < text.size() && text[i + 1] == '{') {
      const std::size_t close = text.find('}', i);
      if (close == std::string::npos) throw std::runtime_error(file.string() + ": unterminated ${");
      const std::string inner = text.substr(i + 2, close - i - 2);
      const std::size_t dash = inner.find('-');
      if (dash == std::string::npos) {
        throw std::runtime_error(file.string() + ": ${" + inner + "} has no default; give it one");
      }
      out += inner.substr(dash + 1);
      i = close;
    } else {
      throw std::runtime_error(file.string() + ": bare $ (write ${NAME:-default} or $$)");
    }
  }
  return out;
}

std::map<std::string, std::string> string_map(const YAML::Node& node) {
  std::map<std::string, std::string> out;
  if (node.IsMap()) {
    for (const auto& kv : node) out[kv.first.as<std::string>()] = kv.second.as<std::string>();
  } else if (node.IsSequence()) {  // KEY=VALUE list form
    for (const YAML::Node& item : node) {
      const std::string s = item.as<std::string>();
      const std::size_t eq = s.find('=');
      out[s.substr(0, eq)] = eq == std::string::npos ? "" : s.substr(eq + 1);
    }
  }
  return out;
}

std::vector<std::string> string_list(const YAML::Node& node) {
  std::vector<std::string> out;
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) out.push_back(item.as<std::string>());
  } else if (node.IsMap()) {
    for (const auto& kv : node) out.push_back(kv.first.as<std::string>());
  }
  return out;
}

}  // namespace

StackDescription read_launch_file(const std::filesystem::path& file, const std::string& dirname,
                                  const std::map<std::string, std::string>& args) {
  return LaunchReader(file, dirname, args).read();
}

namespace {

YAML::Node load_compose_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::stringstream text;
  text << in.rdbuf();
  return YAML::Load(interpolate_compose_defaults(text.str(), file));
}

/// The container path of a `source:target[:mode]` volume.
std::string volume_target(const std::string& spec) {
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos) return spec;
  const std::string rest = spec.substr(colon + 1);
  return rest.substr(0, rest.find(':'));
}

/// @p over merged into @p base as `docker compose -f base -f over` does for what this reader
/// reads: environment by variable, volumes by container path, any other key replaced.
void merge_service(YAML::Node base, const YAML::Node& over) {
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    if (key == "environment" && base["environment"]) {
      std::map<std::string, std::string> env = string_map(base["environment"]);
      for (const auto& [name, value] : string_map(kv.second)) env[name] = value;
      YAML::Node merged(YAML::NodeType::Map);
      for (const auto& [name, value] : env) merged[name] = value;
      base["environment"] = merged;
    } else if (key == "volumes" && base["volumes"]) {
      std::vector<std::string> specs;
      for (const YAML::Node& v : base["volumes"]) specs.push_back(v.as<std::string>());
      for (const YAML::Node& v : kv.second) {
        const std::string spec = v.as<std::string>();
        const auto same = std::find_if(specs.begin(), specs.end(),
                                       [&](const std::string& s) { return volume_target(s) == volume_target(spec); });
        if (same != specs.end()) {
          *same = spec;
        } else {
          specs.push_back(spec);
        }
      }
      YAML::Node merged(YAML::NodeType::Sequence);
      for (const std::string& spec : specs) merged.push_back(spec);
      base["volumes"] = merged;
    } else {
      base[key] = YAML::Clone(kv.second);
    }
  }
}

}  // namespace

StackDescription read_compose_file(const std::filesystem::path& file, ComposeExtras* extras) {
  return read_compose_files({file}, extras);
}

StackDescription read_compose_files(const std::vector<std::filesystem::path>& files, ComposeExtras* extras) {
  if (files.empty()) throw std::runtime_error("no compose file");
  const std::filesystem::path& file = files.front();
  YAML::Node root = load_compose_file(file);
  for (std::size_t i = 1; i < files.size(); ++i) {
    const YAML::Node over = load_compose_file(files[i]);
    if (!over["services"] || !over["services"].IsMap()) throw std::runtime_error(files[i].string() + ": no services:");
    for (const auto& kv : over["services"]) {
      const std::string service = kv.first.as<std::string>();
      if (!root["services"][service]) {
        throw std::runtime_error(files[i].string() + ": service " + service + " is not in " + file.string());
      }
      merge_service(root["services"][service], kv.second);
    }
  }
  const YAML::Node services = root["services"];
  if (!services || !services.IsMap()) throw std::runtime_error(file.string() + ": no services:");
  StackDescription nodes;
  for (const auto& kv : services) {
    const std::string service = kv.first.as<std::string>();
    const YAML::Node s = kv.second;
    const std::vector<std::string> command = s["command"] ? string_list(s["command"]) : std::vector<std::string>{};
    if (extras != nullptr) {
      if (s["depends_on"]) extras->depends_on[service] = string_list(s["depends_on"]);
      if (s["image"]) extras->image[service] = s["image"].as<std::string>();
      if (s["networks"] && s["networks"].IsMap()) {
        for (const auto& net : s["networks"]) {
          if (net.second.IsMap() && net.second["ipv4_address"]) {
            extras->ipv4_address[service] = net.second["ipv4_address"].as<std::string>();
          }
        }
      }
      for (const YAML::Node& v : s["volumes"] ? s["volumes"] : YAML::Node(YAML::NodeType::Sequence)) {
        const std::string spec = v.as<std::string>();  // volume:target[:mode]
        const std::size_t colon = spec.find(':');
        if (colon == std::string::npos) continue;
        const std::string rest = spec.substr(colon + 1);
        const std::string target = rest.substr(0, rest.find(':'));
        extras->volumes[service][target] = spec.substr(0, colon);
        const std::size_t mode = rest.find(':');
        if (mode != std::string::npos && rest.substr(mode + 1) == "ro") extras->read_only[service].insert(target);
      }
    }
    if (service == "discovery") {
      if (extras != nullptr) extras->discovery_command = command;
      continue;
    }
    if (command.empty()) throw std::runtime_error(where(file, s) + ": service " + service + " has no command list");
    NodeDescription node;
    node.exec = command[0];
    std::string name = node.exec;
    for (std::size_t i = 1; i < command.size(); ++i) {
      const std::string& a = command[i];
      const bool has_next = i + 1 < command.size();
      if (a == "--params-file" && has_next) {
        node.param_files.push_back(normal_path(command[++i]));
      } else if ((a == "-p" || a == "--param") && has_next) {
        const std::string& assignment = command[++i];
        const std::size_t assign = assignment.find(":=");
        if (assign == std::string::npos) {
          throw std::runtime_error(where(file, s) + ": " + service + ": '" + assignment + "' is not name:=value");
        }
        node.params[assignment.substr(0, assign)] = canonical(YAML::Load(assignment.substr(assign + 2)));
      } else if (a == "--name" && has_next) {
        name = command[++i];
      } else {
        throw std::runtime_error(where(file, s) + ": " + service + ": unexpected argument '" + a + "'");
      }
    }
    if (name != service) {
      throw std::runtime_error(where(file, s) + ": service " + service + " runs node '" + name +
                               "'; name the service after its node");
    }
    const std::string restart = s["restart"] ? s["restart"].as<std::string>() : "no";
    node.respawn = restart == "on-failure" || restart == "always" || restart == "unless-stopped";
    if (s["environment"]) node.env = string_map(s["environment"]);
    nodes.emplace(service, std::move(node));
  }
  return nodes;
}

std::vector<std::string> differences(const StackDescription& launch, const StackDescription& compose,
                                     const ContainerOnlyParams& container_only) {
  std::vector<std::string> out;
  for (const auto& [name, l] : launch) {
    const auto it = compose.find(name);
    if (it == compose.end()) {
      out.push_back("node " + name + " is in the launch file but has no compose service");
      continue;
    }
    const NodeDescription& c = it->second;
    if (c.exec != l.exec) out.push_back(name + ": exec " + l.exec + " in the launch file, " + c.exec + " in compose");
    if (c.param_files != l.param_files) {
      const auto join = [](const std::vector<std::string>& v) {
        std::string s;
        for (const auto& f : v) s += (s.empty() ? "" : " ") + f;
        return "[" + s + "]";
      };
      out.push_back(name + ": parameter files " + join(l.param_files) + " in the launch file, " +
                    join(c.param_files) + " in compose");
    }
    for (const auto& [param, value] : l.params) {
      const auto p = c.params.find(param);
      if (p == c.params.end()) {
        out.push_back(name + ": " + param + ":=" + value + " in the launch file, not in compose");
      } else if (p->second != value) {
        out.push_back(name + ": " + param + ":=" + value + " in the launch file, :=" + p->second + " in compose");
      }
    }
    const auto allowed = container_only.find(name);
    for (const auto& [param, value] : c.params) {
      if (l.params.count(param) != 0) continue;
      if (allowed != container_only.end() && allowed->second.count(param) != 0) continue;
      out.push_back(name + ": " + param + ":=" + value + " in compose, not in the launch file");
    }
    if (c.respawn != l.respawn) {
      out.push_back(name + ": respawn " + (l.respawn ? "true" : "false") + " in the launch file, restart " +
                    (c.respawn ? "on failure" : "never") + " in compose");
    }
    for (const auto& [var, value] : l.env) {
      const auto e = c.env.find(var);
      if (e == c.env.end() || e->second != value) {
        out.push_back(name + ": " + var + "=" + value + " in the launch file, " +
                      (e == c.env.end() ? std::string("unset") : e->second) + " in compose");
      }
    }
  }
  for (const auto& [name, c] : compose) {
    if (launch.count(name) == 0) out.push_back("node " + name + " has a compose service but is not in the launch file");
  }
  return out;
}

}  // namespace ddc::test
