#include "ddc/experiment/family.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/experiment/atomic_file.hpp"
#include "ddc/experiment/cli.hpp"
#include "ddc/experiment/plant_setup.hpp"
#include "ddc/experiment/tune_pid.hpp"

namespace ddc::experiment {
namespace {

namespace fs = std::filesystem;

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

void say(const Progress& progress, const std::string& line) {
  if (progress) progress(line);
}

std::string resolve(const fs::path& dir, const std::string& path) {
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (dir / p).lexically_normal().string();
}

std::string required_string(const YAML::Node& node, const std::string& key, const std::string& where) {
  const YAML::Node value = node[key];
  if (!value || !value.IsScalar()) throw std::runtime_error(where + ": missing string '" + key + "'");
  return value.as<std::string>();
}

ExperimentSetup make_setup(const std::string& plant_path, const std::string& controller_path,
                           const std::string& experiment_path, const std::string& table_path,
                           std::uint64_t seed, const std::vector<std::string>& overlays = {}) {
  ExperimentConfig config = load_experiment_config(experiment_path, overlays);
  config.seed = seed;
  return ExperimentSetup{load_plant_file(plant_path),
                         controller::load_controller_params(controller_path, overlays),
                         std::move(config), muscle::JointMuscleTable::load(table_path)};
}

/// PID1 and PID2 with @p pid1 / @p pid2 at every target, on the evaluation plant noise of
/// the setup's seed — the same runs run_experiment makes for them.
std::vector<RunMetrics> run_pids(const ExperimentSetup& setup, const control::Pid1Params& pid1_params,
                                 const control::Pid2Params& pid2_params) {
  const Seeds seeds(setup.experiment.seed);
  const muscle::MuscleCommandMapper mapper = setup.mapper();
  control::Pid1 pid1(pid1_params);
  control::Pid2 pid2(pid2_params);
  control::Controller* const controllers[] = {&pid1, &pid2};
  std::vector<RunMetrics> out;
  for (std::size_t ti = 0; ti < setup.experiment.targets_kmh.size(); ++ti) {
    const double target = setup.experiment.targets_kmh[ti];
    for (control::Controller* c : controllers) {
      plant::Plant plant = make_plant(setup, seeds.evaluation_plant(ti));
      const Episode episode =
          run_episode(plant, *c, mapper, make_spec(setup, setup.experiment.run_duration_s, target));
      out.push_back(compute_metrics(episode, std::string(c->name()), target, setup.experiment.bands));
    }
  }
  return out;
}

constexpr double kNever = std::numeric_limits<double>::infinity();

std::string seconds_or_never(double s) { return std::isinf(s) ? std::string("never") : fixed(s, 2); }

}  // namespace

FamilySpec load_family_spec(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  const fs::path dir = fs::path(path).parent_path();
  FamilySpec spec;
  const YAML::Node plants = root["plants"];
  if (!plants || !plants.IsMap() || plants.size() == 0) {
    throw std::runtime_error(path + ": 'plants' must map names to plant files");
  }
  for (const auto& entry : plants) {
    spec.plants.emplace_back(entry.first.as<std::string>(), resolve(dir, entry.second.as<std::string>()));
  }
  const YAML::Node seeds = root["seeds"];
  if (!seeds || !seeds.IsSequence() || seeds.size() == 0) {
    throw std::runtime_error(path + ": 'seeds' must be a non-empty list");
  }
  for (const auto& s : seeds) spec.seeds.push_back(s.as<std::uint64_t>());
  spec.table_path = resolve(dir, required_string(root, "table", path));
  spec.controller_path = resolve(dir, required_string(root, "controller", path));
  spec.experiment_path = resolve(dir, required_string(root, "experiment", path));
  const YAML::Node ddc = root["ddc_configs"];
  if (!ddc || !ddc.IsMap() || ddc.size() == 0) {
    throw std::runtime_error(path + ": 'ddc_configs' must map names to {experiment, controller}");
  }
  for (const auto& entry : ddc) {
    const std::string name = entry.first.as<std::string>();
    const std::string where = path + ": ddc_configs." + name;
    DdcConfig config{name, resolve(dir, required_string(entry.second, "experiment", where)),
                     resolve(dir, required_string(entry.second, "controller", where)), {}};
    if (const YAML::Node overlay = entry.second["overlay"]) {
      if (!overlay.IsScalar()) throw std::runtime_error(where + ".overlay: must be a file name");
      config.overlays.push_back(resolve(dir, overlay.as<std::string>()));
    }
    spec.ddc_configs.push_back(std::move(config));
  }
  return spec;
}

FamilyResult run_family(const FamilySpec& spec, const std::string& out_dir, const Progress& progress) {
  FamilyResult result;
  const fs::path out(out_dir);
  fs::create_directories(out);
  for (const auto& [plant_name, plant_path] : spec.plants) {
    // tune-pid once per plant, with the protocol's own seed (its runs use tuning noise).
    const ExperimentSetup nominal = make_setup(plant_path, spec.controller_path, spec.experiment_path,
                                               spec.table_path, load_experiment_config(spec.experiment_path).seed);
    result.band_fractions = nominal.experiment.bands;
    const TuneReport tuned = tune_pid(nominal);
    const double robot_time = tuned.pid1_outcome.robot_time_s + tuned.pid2_outcome.robot_time_s;
    result.tunings.push_back({plant_name, tuned.pid1, tuned.pid2, robot_time});
    write_file_atomically((out / ("tuned_gains_" + plant_name + ".yaml")).string(), tuned_gains_yaml(tuned));
    say(progress, "family " + plant_name + ": tune-pid " + fixed(robot_time, 0) + " s of robot time");

    for (const std::uint64_t seed : spec.seeds) {
      const ExperimentSetup setup = make_setup(plant_path, spec.controller_path, spec.experiment_path,
                                               spec.table_path, seed);
      for (RunMetrics& m : run_pids(setup, setup.controller.pid1, setup.controller.pid2)) {
        result.rows.push_back({plant_name, m.controller + "_nominal", seed, std::move(m)});
      }
      for (RunMetrics& m : run_pids(setup, tuned.pid1, tuned.pid2)) {
        result.rows.push_back({plant_name, m.controller + "_retuned", seed, std::move(m)});
      }
      for (const DdcConfig& config : spec.ddc_configs) {
        const ExperimentSetup ddc_setup = make_setup(plant_path, config.controller_path,
                                                     config.experiment_path, spec.table_path, seed,
                                                     config.overlays);
        const fs::path run_dir = out / plant_name / (config.name + "_seed" + std::to_string(seed));
        fs::create_directories(run_dir);
        ExperimentResult run = run_experiment(ddc_setup, run_dir.string());
        for (RunMetrics& m : run.table.runs) {
          if (m.controller == "ddc") result.rows.push_back({plant_name, "ddc_" + config.name, seed, std::move(m)});
        }
      }
      say(progress, "family " + plant_name + ": seed " + std::to_string(seed) + " done");
    }
  }
  write_file_atomically((out / "results.json").string(), family_json(result));
  write_file_atomically((out / "family_table.md").string(),
                        family_table(result, load_experiment_config(spec.experiment_path).targets_kmh));
  return result;
}

std::string family_json(const FamilyResult& result) {
  std::ostringstream json;
  json << "{\"runs\": [";
  for (std::size_t i = 0; i < result.rows.size(); ++i) {
    const FamilyRow& r = result.rows[i];
    json << (i ? ",\n  " : "\n  ") << "{\"plant\": \"" << r.plant << "\", \"config\": \"" << r.config
         << "\", \"seed\": " << r.seed << ", \"controller\": \"" << r.metrics.controller
         << "\", \"target_kmh\": " << format_result(r.metrics.target_kmh);
    for (std::size_t b = 0; b < result.band_fractions.size(); ++b) {
      const auto& t = r.metrics.t_conv_s[b];
      json << ", \"" << t_conv_key(result.band_fractions[b]) << "\": " << (t ? format_result(*t) : "null");
    }
    json << ", \"overshoot_pct\": " << format_result(r.metrics.overshoot_pct) << ", \"rms_kmh\": "
         << (r.metrics.rms_kmh ? format_result(*r.metrics.rms_kmh) : "null")
         << ", \"command_tv_deg\": " << format_result(r.metrics.command_tv_deg) << "}";
  }
  json << "\n]}\n";
  return json.str();
}

std::string family_table(const FamilyResult& result, const std::vector<double>& targets_kmh) {
  // (plant, config) in first-seen order → per (target, band): the seeds' T_conv.
  std::vector<std::pair<std::string, std::string>> keys;
  std::map<std::pair<std::string, std::string>, std::map<std::pair<double, std::size_t>, std::vector<double>>> tconv;
  std::map<std::pair<std::string, std::string>, double> worst_overshoot;
  for (const FamilyRow& r : result.rows) {
    const auto key = std::make_pair(r.plant, r.config);
    if (!tconv.count(key)) keys.push_back(key);
    for (std::size_t b = 0; b < result.band_fractions.size(); ++b) {
      const auto& t = r.metrics.t_conv_s[b];
      tconv[key][{r.metrics.target_kmh, b}].push_back(t ? *t : kNever);
    }
    worst_overshoot[key] = std::max(worst_overshoot[key], r.metrics.overshoot_pct);
  }
  std::ostringstream md;
  md << "| plant | config |";
  for (double target : targets_kmh) {
    for (double band : result.band_fractions) {
      md << " T_conv(" << std::lround(band * 100) << " %) @ " << format_number(target) << " km/h |";
    }
  }
  md << " worst overshoot | tune robot time |\n|---|---|";
  for (std::size_t i = 0; i < targets_kmh.size() * result.band_fractions.size(); ++i) md << "---|";
  md << "---|---|\n";
  for (const auto& key : keys) {
    md << "| " << key.first << " | " << key.second << " |";
    for (double target : targets_kmh) {
      for (std::size_t b = 0; b < result.band_fractions.size(); ++b) {
        std::vector<double> v = tconv[key][{target, b}];
        std::sort(v.begin(), v.end());
        const std::size_t n = v.size();
        const double median = n == 0 ? kNever : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
        md << " " << seconds_or_never(median) << " / " << seconds_or_never(n ? v.back() : kNever) << " |";
      }
    }
    md << " " << fixed(worst_overshoot[key], 1) << " % |";
    std::string robot;
    if (key.second.ends_with("_retuned")) {
      for (const FamilyTuning& t : result.tunings) {
        if (t.plant == key.first) robot = fixed(t.robot_time_s / 3600.0, 1) + " h (both PIDs)";
      }
    } else if (key.second.starts_with("ddc_")) {
      robot = "exploration only";
    }
    md << " " << robot << " |\n";
  }
  md << "\nT_conv cells: median / worst over the seeds; never = some seed never converged.\n";
  return md.str();
}

}  // namespace ddc::experiment
