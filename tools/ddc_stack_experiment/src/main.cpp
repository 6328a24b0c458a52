// ddc_stack_experiment — the paper's protocol on the running stack (see stack_protocol.hpp).
// Exit codes: 0 done, 1 the stack failed (a node refused, vanished, or the clock stalled),
// 2 bad command line, 3 done but some run was spoiled by the stack (a controller fault or missing
// ticks: the table says which).
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddc/stack_experiment/stack_client.hpp"
#include "ddc/stack_experiment/stack_protocol.hpp"

namespace {

using ddc::stack_experiment::StackProtocolOptions;

constexpr const char* kUsage = R"(usage: ddc_stack_experiment [options]
Runs DESIGN §5's protocol on the live stack (start it first: ddc_launch bringup/sim.launch.yaml):
record, explore, train, then PID1, PID2, the paper's DDC and the best DDC (config/ddc_best.yaml,
its own exploration and training) at every target from rest; prints the table with the
in-process experiment's figure for the same seed beside each row.
  --out DIR            results.json, comparison.md, frames and plots (default out/stack_experiment)
  --config-dir DIR     experiment.yaml, controller.yaml, ddc_paper.yaml, ddc_best.yaml, plant.yaml,
                       joint_muscle_table.yaml (default: the source tree's config/)
  --seed N             master seed (default experiment.yaml's)
  --exploration-s S    exploration length, sim time (default experiment.yaml's, 60)
  --run-s S            each evaluation run, sim time (default experiment.yaml's, 40)
  --targets A,B        evaluation targets in km/h (default experiment.yaml's)
  --controllers LIST   of pid1,pid2,ddc,ddc_best (default all four)
  --timeout S          wall-time bound of every wait and request (default 60)
  --no-in-process      skip the in-process reference
  --no-plots           skip gnuplot
Environment: ROS_DOMAIN_ID, FASTRTPS_DEFAULT_PROFILES_FILE, ROS_DISCOVERY_SERVER
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

double number(const std::string& option, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && v > 0) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(option + " '" + text + "': must be a positive number");
}

StackProtocolOptions parse(int argc, char** argv) {
  StackProtocolOptions o;
  std::string config_dir = DDC_CONFIG_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "--out") {
      o.out_dir = value();
    } else if (a == "--config-dir") {
      config_dir = value();
    } else if (a == "--seed") {
      const std::string v = value();
      try {
        std::size_t used = 0;
        o.seed = std::stoull(v, &used);
        if (used != v.size()) throw std::invalid_argument(v);
      } catch (const std::exception&) {
        throw UsageError("--seed '" + v + "': must be a non-negative integer");
      }
    } else if (a == "--exploration-s") {
      o.exploration_s = number(a, value());
    } else if (a == "--run-s") {
      o.run_s = number(a, value());
    } else if (a == "--targets") {
      o.targets_kmh.clear();
      for (const std::string& t : split(value())) o.targets_kmh.push_back(number(a, t));
    } else if (a == "--controllers") {
      o.controllers = split(value());
    } else if (a == "--timeout") {
      o.timeout = std::chrono::seconds(static_cast<long>(number(a, value())));
    } else if (a == "--no-in-process") {
      o.in_process = false;
    } else if (a == "--no-plots") {
      o.plots = false;
    } else {
      throw UsageError("unknown option '" + a + "'");
    }
  }
  o.experiment_path = config_dir + "/experiment.yaml";
  o.controller_path = config_dir + "/controller.yaml";
  o.paper_path = config_dir + "/ddc_paper.yaml";
  o.best_path = config_dir + "/ddc_best.yaml";
  o.plant_path = config_dir + "/plant.yaml";
  o.table_path = config_dir + "/joint_muscle_table.yaml";
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  StackProtocolOptions options;
  try {
    options = parse(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "ddc_stack_experiment: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    const auto result = ddc::stack_experiment::run_stack_experiment(
        options, [](const std::string& line) { std::cerr << line << std::endl; });
    std::cout << ddc::stack_experiment::format_comparison(result);
    if (result.problems() > 0) {
      std::cerr << "ddc_stack_experiment: " << result.problems() << " of " << result.rows.size()
                << " runs were spoiled by the stack (see the 'stack problem' column): their figures measure the "
                   "stack, not the controller; rerun on a quieter machine or at a lower real_time_factor\n";
    }
    std::cout << "stack protocol: " << result.wall_s << " s of wall time\n"
              << "results: " << options.out_dir << "/results.json, " << options.out_dir << "/comparison.md\n"
              << "plots:   " << options.out_dir << "/plots/overview.png, " << options.out_dir << "/plots/<run>.png\n";
    return result.problems() > 0 ? 3 : 0;
  } catch (const std::exception& e) {
    std::cerr << "ddc_stack_experiment: " << e.what() << "\n";
    return 1;
  }
}
