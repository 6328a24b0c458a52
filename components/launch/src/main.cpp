// ddc_launch: starts a ROS 2 YAML launch file's processes and supervises them.
//   ddc_launch FILE [name:=value ...] [--dry-run] [--list] [--log-dir DIR] [--shutdown-timeout S]
//              [--transition-timeout S]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ddc/launch/exec_table.hpp"
#include "ddc/launch/parser.hpp"
#include "ddc/launch/subprocess.hpp"
#include "ddc/launch/supervisor.hpp"
#include "node_control.hpp"

namespace {

using namespace ddc::launch;

constexpr std::chrono::seconds kProbeTimeout{60};

struct Options {
  std::string file;
  std::vector<std::pair<std::string, std::string>> arguments;
  bool dry_run = false;
  bool list = false;
  std::string log_dir;
  SupervisorOptions supervisor;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void print_usage() {
  std::fputs(
      "usage: ddc_launch FILE [name:=value ...] [--dry-run] [--list] [--log-dir DIR]\n"
      "                  [--shutdown-timeout S] [--transition-timeout S]\n"
      "  FILE                   a ROS 2 YAML launch file (launch: [...])\n"
      "  name:=value            a launch argument (an `arg` of the file)\n"
      "  --dry-run              resolve and validate everything (each node's parameters against its\n"
      "                         declarations), print the resolved set, start nothing\n"
      "  --list                 print the nodes: name, exec (or plugin), container\n"
      "  --log-dir DIR          this run's log directory (default $DDC_LOG_DIR/<UTC>-<pid>, or\n"
      "                         log/launch/<UTC>-<pid>, with a `latest` link beside it)\n"
      "  --shutdown-timeout S   SIGKILL a process group S s after its SIGTERM (default 5)\n"
      "  --transition-timeout S bound of each lifecycle call at shutdown (default 5)\n"
      "Executables: a path, else $DDC_EXEC_PATH (colon-separated), else the build tree, else $PATH.\n",
      stderr);
}

std::chrono::milliseconds parse_seconds(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double s = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(s > 0) || s > 3600) {
    throw UsageError(option + " " + text + ": expected seconds in (0, 3600]");
  }
  return std::chrono::milliseconds(static_cast<long long>(s * 1000));
}

Options parse_command_line(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--dry-run") {
      o.dry_run = true;
    } else if (a == "--list") {
      o.list = true;
    } else if (a == "--log-dir") {
      o.log_dir = value();
    } else if (a == "--shutdown-timeout") {
      o.supervisor.shutdown_timeout = parse_seconds(a, value());
    } else if (a == "--transition-timeout") {
      o.supervisor.transition_timeout = parse_seconds(a, value());
    } else if (a == "--help" || a == "-h") {
      print_usage();
      std::exit(0);
    } else if (a.find(":=") != std::string::npos) {
      try {
        o.arguments.push_back(parse_launch_argument(a));
      } catch (const LaunchError& e) {
        throw UsageError(e.what());
      }
    } else if (a.starts_with("-")) {
      throw UsageError("unknown option '" + a + "'");
    } else if (o.file.empty()) {
      o.file = a;
    } else {
      throw UsageError("a second launch file '" + a + "' (launch arguments are name:=value)");
    }
  }
  if (o.file.empty()) throw UsageError("no launch file");
  return o;
}

std::vector<std::string> list_plugins(const std::string& container_path) {
  const CommandResult r = run_command({container_path, "--list-plugins"}, current_environment(), kProbeTimeout);
  if (r.exit_code != 0) throw std::runtime_error("--list-plugins failed: " + r.output);
  std::vector<std::string> plugins;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) plugins.push_back(line);
  }
  return plugins;
}

std::string trim(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

/// The --check-params probe of every node and composable node; returns the errors.
std::vector<std::string> check_parameters(const LaunchDescription& d, int& checked) {
  std::vector<std::string> errors;
  auto probe = [&](const std::vector<std::string>& argv, const Process& p, const std::string& what,
                   const SourceLocation& where) {
    ++checked;
    const CommandResult r = run_command(argv, p.environment, kProbeTimeout);
    if (r.exit_code == 0) return;
    std::string reason = r.timed_out ? "no answer within " + std::to_string(kProbeTimeout.count()) + " s"
                                     : trim(r.output);
    if (reason.empty()) reason = "exit code " + std::to_string(r.exit_code);
    errors.push_back(where.text() + ": " + what + ": " + reason);
  };
  for (const Process& p : d.processes) {
    if (p.kind == ProcessKind::Node) {
      std::vector<std::string> argv = p.argv;
      argv.push_back("--check-params");
      probe(argv, p, "node '" + p.label + "' (" + p.exec + ")", p.where);
    }
    for (const ComposableNode& c : p.composable_nodes) {
      std::vector<std::string> argv = {p.path, "--check-params", c.plugin};
      if (!c.full_name.empty()) argv.insert(argv.end(), {"--name", c.full_name});
      for (const auto& f : c.parameters.files) argv.insert(argv.end(), {"--params-file", f});
      for (const auto& v : c.parameters.values) argv.insert(argv.end(), {"-p", v.name + ":=" + v.value});
      probe(argv, p, "composable node '" + (c.full_name.empty() ? c.plugin : c.full_name) + "' (" + c.plugin + ")",
            c.where);
    }
  }
  return errors;
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists, so every thread (DDS's too) inherits the mask and the signals wait
  // for the supervisor's sigtimedwait.
  block_launcher_signals();
  Options options;
  try {
    options = parse_command_line(argc, argv);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "ddc_launch: %s\n", e.what());
    print_usage();
    return 2;
  }

  LaunchDescription description;
  try {
    ParseOptions parse;
    parse.arguments = options.arguments;
    parse.resolver = ExecResolver::from_environment(built_in_executables());
    parse.list_plugins = list_plugins;
    parse.environment = current_environment();
    description = parse_launch_file(options.file, parse);
  } catch (const LaunchError& e) {
    std::fprintf(stderr, "ddc_launch: %s\n", e.what());
    return 1;
  }

  if (options.list) {
    std::cout << list_nodes(description);
    return 0;
  }
  if (options.dry_run) {
    std::cout << describe(description) << std::flush;
    int checked = 0;
    std::vector<std::string> errors;
    try {
      errors = check_parameters(description, checked);
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
    for (const auto& e : errors) std::fprintf(stderr, "ddc_launch: %s\n", e.c_str());
    if (!errors.empty()) {
      std::fprintf(stderr, "ddc_launch: %zu of %d parameter checks failed\n", errors.size(), checked);
      return 1;
    }
    std::cout << "parameters checked against the declarations of " << checked << " node(s): ok\n";
    return 0;
  }

  try {
    Console console;
    RunLog log(options.log_dir.empty() ? make_default_run_dir() : options.log_dir, console);
    DdsNodeControl control(description);
    Supervisor supervisor(description, control, log, console, options.supervisor);
    return supervisor.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ddc_launch: %s\n", e.what());
    return 1;
  }
}
