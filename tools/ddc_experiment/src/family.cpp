#include "ddc/experiment/family.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/experiment/atomic_file.hpp"
#include "ddc/experiment/cli.hpp"
#include "ddc/experiment/parallel.hpp"
#include "ddc/experiment/plant_setup.hpp"
#include "ddc/experiment/predictive_runs.hpp"
#include "ddc/experiment/tune_pid.hpp"

namespace ddc::experiment {
namespace {

namespace fs = std::filesystem;

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string resolve(const fs::path& dir, const std::string& path) {
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (dir / p).lexically_normal().string();
}

/// A configuration's `overlay`: one file, or a list of files applied in order (none if absent).
std::vector<std::string> overlays_of(const YAML::Node& entry, const fs::path& dir, const std::string& where) {
  std::vector<std::string> overlays;
  const YAML::Node overlay = entry["overlay"];
  if (!overlay) return overlays;
  if (overlay.IsScalar()) {
    overlays.push_back(resolve(dir, overlay.as<std::string>()));
  } else if (overlay.IsSequence()) {
    for (const auto& file : overlay) {
      if (!file.IsScalar()) throw std::runtime_error(where + ".overlay: must list file names");
      overlays.push_back(resolve(dir, file.as<std::string>()));
    }
  } else {
    throw std::runtime_error(where + ".overlay: must be a file name or a list of them");
  }
  return overlays;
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

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

std::string hex64(std::uint64_t value) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(value));
  return buffer;
}

/// A JSON string literal.
std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// One unit of the pool and of sharding (family.hpp: family_group_count).
enum class GroupKind { kTune, kDdc, kNominal, kPredictive };
struct Group {
  GroupKind kind;
  std::size_t plant = 0;
  std::size_t config = 0;  ///< kDdc: index into ddc_configs; kPredictive: into predictive_configs
  std::size_t seed = 0;    ///< kDdc, kNominal: index into seeds
};

bool wanted(const std::vector<std::string>& controllers, const char* name) {
  return controllers.empty() || std::find(controllers.begin(), controllers.end(), name) != controllers.end();
}

/// Longest groups first (a tune-pid is ~1000 runs), so the pool's last tasks are short;
/// only those with a row of @p controllers (empty = all).
std::vector<Group> family_groups(const FamilySpec& spec, const std::vector<std::string>& controllers = {}) {
  std::vector<Group> groups;
  const std::size_t plants = spec.plants.size();
  const bool pid = wanted(controllers, "pid1") || wanted(controllers, "pid2");
  if (pid) {
    for (std::size_t p = 0; p < plants; ++p) groups.push_back({GroupKind::kTune, p, 0, 0});
  }
  for (std::size_t p = 0; p < plants && wanted(controllers, "ddc"); ++p) {
    for (std::size_t c = 0; c < spec.ddc_configs.size(); ++c) {
      for (std::size_t s = 0; s < spec.seeds.size(); ++s) groups.push_back({GroupKind::kDdc, p, c, s});
    }
  }
  for (std::size_t p = 0; p < plants && (wanted(controllers, "spc") || wanted(controllers, "deepc")); ++p) {
    for (std::size_t c = 0; c < spec.predictive_configs.size(); ++c) {
      for (std::size_t s = 0; s < spec.seeds.size(); ++s) groups.push_back({GroupKind::kPredictive, p, c, s});
    }
  }
  for (std::size_t p = 0; p < plants && pid; ++p) {
    for (std::size_t s = 0; s < spec.seeds.size(); ++s) groups.push_back({GroupKind::kNominal, p, 0, s});
  }
  return groups;
}

/// Every setup the groups need, loaded once before the pool starts (so no worker parses
/// YAML); a group copies one and sets its seed.
struct Setups {
  std::vector<ExperimentSetup> pid;               ///< per plant: controller.yaml + protocol
  std::vector<std::vector<ExperimentSetup>> ddc;  ///< per plant, per DDC configuration
  std::vector<std::vector<ExperimentSetup>> predictive;  ///< per plant, per SPC/DeePC configuration
};

Setups load_setups(const FamilySpec& spec, const std::vector<std::string>& controllers) {
  Setups setups;
  const std::uint64_t protocol_seed = load_experiment_config(spec.experiment_path).seed;
  for (const auto& plant : spec.plants) {
    setups.pid.push_back(make_setup(plant.second, spec.controller_path, spec.experiment_path,
                                    spec.table_path, protocol_seed));
    auto& ddc = setups.ddc.emplace_back();
    for (const DdcConfig& config : spec.ddc_configs) {
      ddc.push_back(make_setup(plant.second, config.controller_path, config.experiment_path,
                               spec.table_path, protocol_seed, config.overlays));
    }
    auto& predictive = setups.predictive.emplace_back();
    for (const DdcConfig& config : spec.predictive_configs) {
      ExperimentSetup& setup = predictive.emplace_back(make_setup(
          plant.second, config.controller_path, config.experiment_path, spec.table_path, protocol_seed, config.overlays));
      setup.experiment.controllers.clear();
      for (const char* name : {"spc", "deepc"}) {
        if (wanted(controllers, name)) setup.experiment.controllers.push_back(name);
      }
    }
  }
  return setups;
}

ExperimentSetup with_seed(ExperimentSetup setup, std::uint64_t seed) {
  setup.experiment.seed = seed;
  return setup;
}

fs::path ddc_run_dir(const fs::path& out, const FamilySpec& spec, const Group& g) {
  if (g.kind == GroupKind::kPredictive) {
    return out / spec.plants[g.plant].first /
           ("predictive_" + spec.predictive_configs[g.config].name + "_seed" + std::to_string(spec.seeds[g.seed]));
  }
  return out / spec.plants[g.plant].first /
         (spec.ddc_configs[g.config].name + "_seed" + std::to_string(spec.seeds[g.seed]));
}

/// Closed-loop runs a group makes at most (the ETA's unit).
std::size_t planned_runs(const Setups& setups, const FamilySpec& spec, const Group& g) {
  const std::size_t targets = setups.pid[g.plant].experiment.targets_kmh.size();
  switch (g.kind) {
    case GroupKind::kTune:
      return planned_tune_runs(setups.pid[g.plant].experiment) + spec.seeds.size() * 2 * targets;
    case GroupKind::kDdc:  // exploration, then PID1, PID2 and DDC at each target
      return 1 + 3 * setups.ddc[g.plant][g.config].experiment.targets_kmh.size();
    case GroupKind::kNominal:
      return 2 * targets;
    case GroupKind::kPredictive:  // exploration, then SPC and DeePC at each target
      return 1 + setups.predictive[g.plant][g.config].experiment.controllers.size() * targets;
  }
  return 0;
}

/// Groups of one kind cost alike (the ETA's estimate): "tune", "nominal" or the DDC config.
std::string group_kind(const FamilySpec& spec, const Group& g) {
  switch (g.kind) {
    case GroupKind::kTune: return "tune";
    case GroupKind::kDdc: return "ddc_" + spec.ddc_configs[g.config].name;
    case GroupKind::kNominal: return "nominal";
    case GroupKind::kPredictive: return "predictive_" + spec.predictive_configs[g.config].name;
  }
  return "";
}

struct GroupOutcome {
  std::vector<FamilyRow> rows;
  std::optional<FamilyTuning> tuning;
  std::size_t runs = 0;  ///< closed-loop runs made
  std::string label;     ///< for the progress line
};

/// Runs one group; it reads only @p spec and @p setups and writes only its own files.
GroupOutcome run_group(const FamilySpec& spec, const Setups& setups, const Group& g, const fs::path& out) {
  const std::string& plant = spec.plants[g.plant].first;
  GroupOutcome o;
  switch (g.kind) {
    case GroupKind::kTune: {
      // tune-pid once per plant, with the protocol's own seed (its runs use tuning noise).
      const ExperimentSetup& nominal = setups.pid[g.plant];
      const TuneReport tuned = tune_pid(nominal);
      const double robot_time = tuned.pid1_outcome.robot_time_s + tuned.pid2_outcome.robot_time_s;
      o.tuning = FamilyTuning{plant, tuned.pid1, tuned.pid2, robot_time};
      write_file_atomically((out / ("tuned_gains_" + plant + ".yaml")).string(), tuned_gains_yaml(tuned));
      o.runs = static_cast<std::size_t>(tuned.pid1_outcome.runs + tuned.pid2_outcome.runs);
      for (const std::uint64_t seed : spec.seeds) {
        for (RunMetrics& m : run_pids(with_seed(nominal, seed), tuned.pid1, tuned.pid2)) {
          o.rows.push_back({plant, m.controller + "_retuned", seed, std::move(m)});
          ++o.runs;
        }
      }
      o.label = plant + ": tune-pid (" + fixed(robot_time, 0) + " s of robot time), pid1/pid2_retuned for " +
                std::to_string(spec.seeds.size()) + " seeds";
      break;
    }
    case GroupKind::kDdc: {
      const DdcConfig& config = spec.ddc_configs[g.config];
      const std::uint64_t seed = spec.seeds[g.seed];
      // The run's trajectories live only until its metrics are taken: memory stays flat.
      ExperimentResult run = run_experiment(with_seed(setups.ddc[g.plant][g.config], seed),
                                            ddc_run_dir(out, spec, g).string());
      o.runs = 1 + run.runs.size();
      for (RunMetrics& m : run.table.runs) {
        if (m.controller == "ddc") o.rows.push_back({plant, "ddc_" + config.name, seed, std::move(m)});
      }
      o.label = plant + ": ddc_" + config.name + " seed " + std::to_string(seed);
      break;
    }
    case GroupKind::kPredictive: {
      const DdcConfig& config = spec.predictive_configs[g.config];
      const std::uint64_t seed = spec.seeds[g.seed];
      ExperimentResult run = run_experiment(with_seed(setups.predictive[g.plant][g.config], seed),
                                            ddc_run_dir(out, spec, g).string());
      o.runs = 1 + run.runs.size();
      for (RunMetrics& m : run.table.runs) {
        o.rows.push_back({plant, m.controller + "_" + config.name, seed, std::move(m)});
      }
      o.label = plant + ": spc/deepc_" + config.name + " seed " + std::to_string(seed);
      break;
    }
    case GroupKind::kNominal: {
      const std::uint64_t seed = spec.seeds[g.seed];
      const ExperimentSetup setup = with_seed(setups.pid[g.plant], seed);
      for (RunMetrics& m : run_pids(setup, setup.controller.pid1, setup.controller.pid2)) {
        o.rows.push_back({plant, m.controller + "_nominal", seed, std::move(m)});
        ++o.runs;
      }
      o.label = plant + ": pid1/pid2_nominal seed " + std::to_string(seed);
      break;
    }
  }
  return o;
}

std::size_t index_of(const std::vector<std::string>& names, const std::string& name, const char* what) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::runtime_error(std::string("unknown ") + what + " '" + name + "'");
  return static_cast<std::size_t>(it - names.begin());
}

/// Rows by plant, configuration and seed (family order); within those a group made them in
/// target order, which the stable sort keeps.
void order_rows(std::vector<FamilyRow>& rows, const std::vector<std::string>& plants,
                const std::vector<std::string>& configs, const std::vector<std::uint64_t>& seeds) {
  const auto key = [&](const FamilyRow& r) {
    const auto seed = std::find(seeds.begin(), seeds.end(), r.seed);
    if (seed == seeds.end()) throw std::runtime_error("unknown seed " + std::to_string(r.seed));
    return std::make_tuple(index_of(plants, r.plant, "plant"), index_of(configs, r.config, "configuration"),
                           static_cast<std::size_t>(seed - seeds.begin()));
  };
  std::vector<std::pair<std::tuple<std::size_t, std::size_t, std::size_t>, std::size_t>> keyed;
  for (std::size_t i = 0; i < rows.size(); ++i) keyed.emplace_back(key(rows[i]), i);
  std::stable_sort(keyed.begin(), keyed.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<FamilyRow> sorted;
  sorted.reserve(rows.size());
  for (const auto& [k, i] : keyed) sorted.push_back(std::move(rows[i]));
  rows = std::move(sorted);
}

std::vector<std::string> plant_names(const FamilySpec& spec) {
  std::vector<std::string> names;
  for (const auto& plant : spec.plants) names.push_back(plant.first);
  return names;
}

constexpr const char* kShardFile = "shard.json";
constexpr const char* kShardFormat = "ddc_experiment family shard 1";

std::string number_list(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + format_number(values[i]);
  return out + "]";
}

std::string seed_list(const std::vector<std::uint64_t>& seeds) {
  std::string out = "[";
  for (std::size_t i = 0; i < seeds.size(); ++i) out += (i ? ", " : "") + std::to_string(seeds[i]);
  return out + "]";
}

std::string string_list(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + json_string(names[i]);
  return out + "]";
}

std::string optional_number(const std::optional<double>& value) {
  return value ? format_number(*value) : std::string("null");
}

/// shard.json: what merge checks, and the shard's rows and tunings at full precision
/// (format_number round-trips), so the merged table is computed from the same doubles.
std::string shard_manifest(const FamilySpec& spec, const Shard& shard, const std::vector<std::size_t>& groups,
                           const FamilyResult& result, const ExperimentConfig& protocol) {
  std::ostringstream json;
  json << "{\"format\": " << json_string(kShardFormat) << ",\n \"program\": " << json_string(program_version())
       << ",\n \"family_file\": " << json_string(fs::absolute(spec.source_path).lexically_normal().string())
       << ",\n \"family_hash\": \"" << hex64(spec.family_hash) << "\",\n \"inputs_hash\": \""
       << hex64(spec.inputs_hash) << "\",\n \"seeds\": " << seed_list(spec.seeds)
       << ",\n \"plants\": " << string_list(plant_names(spec))
       << ",\n \"configs\": " << string_list(family_configs(spec)) << ",\n \"shard\": " << shard.index
       << ",\n \"shards\": " << shard.count << ",\n \"groups\": [";
  for (std::size_t i = 0; i < groups.size(); ++i) json << (i ? ", " : "") << groups[i];
  json << "],\n \"total_groups\": " << family_group_count(spec)
       << ",\n \"band_fractions\": " << number_list(result.band_fractions)
       << ",\n \"targets_kmh\": " << number_list(protocol.targets_kmh)
       << ",\n \"never_s\": " << format_number(protocol.run_duration_s) << ",\n \"tunings\": [";
  for (std::size_t i = 0; i < result.tunings.size(); ++i) {
    const FamilyTuning& t = result.tunings[i];
    json << (i ? ",\n  " : "\n  ") << "{\"plant\": " << json_string(t.plant) << ", \"pid1\": ["
         << format_number(t.pid1.kp) << ", " << format_number(t.pid1.ki) << ", " << format_number(t.pid1.kd)
         << "], \"pid2\": [" << format_number(t.pid2.kp) << ", " << format_number(t.pid2.kd) << ", "
         << format_number(t.pid2.t_delay_s) << "], \"robot_time_s\": " << format_number(t.robot_time_s) << "}";
  }
  json << "],\n \"rows\": [";
  for (std::size_t i = 0; i < result.rows.size(); ++i) {
    const FamilyRow& r = result.rows[i];
    json << (i ? ",\n  " : "\n  ") << "{\"plant\": " << json_string(r.plant) << ", \"config\": "
         << json_string(r.config) << ", \"seed\": " << r.seed << ", \"controller\": "
         << json_string(r.metrics.controller) << ", \"target_kmh\": " << format_number(r.metrics.target_kmh)
         << ", \"t_conv_s\": [";
    for (std::size_t b = 0; b < r.metrics.t_conv_s.size(); ++b) {
      json << (b ? ", " : "") << optional_number(r.metrics.t_conv_s[b]);
    }
    json << "], \"overshoot_pct\": " << format_number(r.metrics.overshoot_pct)
         << ", \"rms_kmh\": " << optional_number(r.metrics.rms_kmh)
         << ", \"command_tv_deg\": " << format_number(r.metrics.command_tv_deg);
    if (r.metrics.trust_closed_fraction) {
      json << ", \"trust_closed_fraction\": " << format_number(*r.metrics.trust_closed_fraction);
    }
    json << "}";
  }
  json << "\n]}\n";
  return json.str();
}

std::vector<double> doubles(const YAML::Node& node) {
  std::vector<double> out;
  for (const auto& v : node) out.push_back(v.as<double>());
  return out;
}

std::vector<std::uint64_t> seeds_of(const YAML::Node& root) {
  std::vector<std::uint64_t> seeds;
  for (const auto& n : root["seeds"]) seeds.push_back(n.as<std::uint64_t>());
  return seeds;
}

std::optional<double> optional_double(const YAML::Node& node) {
  if (node.IsNull()) return std::nullopt;
  return node.as<double>();
}

/// One shard folder, read and checked for shape.
struct ShardFolder {
  std::string dir;
  YAML::Node root;
  int index = 0;
  int count = 0;
};

ShardFolder read_shard(const std::string& dir) {
  const fs::path path = fs::path(dir) / kShardFile;
  if (!fs::exists(path)) {
    throw MergeError(dir + ": no " + std::string(kShardFile) + " (not the output of `family --shard K/N`)");
  }
  ShardFolder folder{dir, {}, 0, 0};
  try {
    folder.root = YAML::LoadFile(path.string());
    if (!folder.root["format"] || folder.root["format"].as<std::string>() != kShardFormat) {
      throw MergeError(path.string() + ": not a " + std::string(kShardFormat) + " file");
    }
    folder.index = folder.root["shard"].as<int>();
    folder.count = folder.root["shards"].as<int>();
  } catch (const YAML::Exception& e) {
    throw MergeError(path.string() + ": " + e.what());
  }
  return folder;
}

constexpr double kNever = std::numeric_limits<double>::infinity();

std::string seconds_or_never(double s) { return std::isinf(s) ? std::string("never") : fixed(s, 2); }

}  // namespace

FamilySpec load_family_spec(const std::string& path) {
  YAML::Node root;
  const std::string bytes = read_bytes(path);
  try {
    root = YAML::Load(bytes);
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
  for (const auto& s : seeds) {
    const std::uint64_t seed = s.as<std::uint64_t>();
    if (std::find(spec.seeds.begin(), spec.seeds.end(), seed) != spec.seeds.end()) {
      throw std::runtime_error(path + ": seeds: " + std::to_string(seed) + " is listed twice");
    }
    spec.seeds.push_back(seed);
  }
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
    config.overlays = overlays_of(entry.second, dir, where);
    spec.ddc_configs.push_back(std::move(config));
  }
  if (const YAML::Node predictive = root["predictive_configs"]) {
    if (!predictive.IsMap() || predictive.size() == 0) {
      throw std::runtime_error(path + ": 'predictive_configs' must map names to {experiment, controller}");
    }
    for (const auto& entry : predictive) {
      const std::string name = entry.first.as<std::string>();
      const std::string where = path + ": predictive_configs." + name;
      DdcConfig config{name, resolve(dir, required_string(entry.second, "experiment", where)),
                       resolve(dir, required_string(entry.second, "controller", where)), {}};
      config.overlays = overlays_of(entry.second, dir, where);
      spec.predictive_configs.push_back(std::move(config));
    }
  }
  spec.source_path = path;
  spec.family_hash = ddcnet::fnv1a64(bytes);
  // Every input a shard's rows depend on besides the family file (a variant plant's base is
  // not followed: the shipped family names plant.yaml itself).
  std::string inputs = bytes;
  const auto add = [&inputs](const std::string& file) { inputs += '\0' + read_bytes(file); };
  for (const auto& plant : spec.plants) add(plant.second);
  for (const std::string& file : {spec.table_path, spec.controller_path, spec.experiment_path}) add(file);
  for (const std::vector<DdcConfig>* configs : {&spec.ddc_configs, &spec.predictive_configs}) {
    for (const DdcConfig& config : *configs) {
      add(config.experiment_path);
      add(config.controller_path);
      for (const std::string& overlay : config.overlays) add(overlay);
    }
  }
  spec.inputs_hash = ddcnet::fnv1a64(inputs);
  return spec;
}

std::size_t family_group_count(const FamilySpec& spec) { return family_groups(spec).size(); }

std::vector<std::string> family_configs(const FamilySpec& spec) {
  std::vector<std::string> configs = {"pid1_nominal", "pid2_nominal", "pid1_retuned", "pid2_retuned"};
  for (const DdcConfig& config : spec.ddc_configs) configs.push_back("ddc_" + config.name);
  for (const DdcConfig& config : spec.predictive_configs) {
    configs.push_back("spc_" + config.name);
    configs.push_back("deepc_" + config.name);
  }
  return configs;
}

std::string program_version() { return std::string("ddc_experiment ") + DDC_PROJECT_VERSION; }

FamilyResult run_family(const FamilySpec& spec, const std::string& out_dir, const FamilyOptions& options,
                        const Progress& progress) {
  if (options.jobs < 1) throw std::invalid_argument("jobs = " + std::to_string(options.jobs) + ": must be >= 1");
  const Shard shard = options.shard.value_or(Shard{});
  if (shard.count < 1 || shard.index < 1 || shard.index > shard.count) {
    throw std::invalid_argument("shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) +
                                ": must be K/N with 1 <= K <= N");
  }
  if (!options.controllers.empty()) check_controller_list(options.controllers);
  const fs::path out(out_dir);
  fs::create_directories(out);
  const Setups setups = load_setups(spec, options.controllers);
  const std::vector<Group> groups = family_groups(spec, options.controllers);
  std::vector<std::size_t> mine;  // this shard's groups, in start order
  std::vector<SweepProgress::Planned> planned;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    if (i % static_cast<std::size_t>(shard.count) != static_cast<std::size_t>(shard.index - 1)) continue;
    mine.push_back(i);
    planned.push_back({group_kind(spec, groups[i]), planned_runs(setups, spec, groups[i])});
    // Made here, so no two workers race to create a shared parent.
    if (groups[i].kind == GroupKind::kDdc || groups[i].kind == GroupKind::kPredictive) {
      fs::create_directories(ddc_run_dir(out, spec, groups[i]));
    }
  }

  SweepProgress meter("family", std::move(planned), options.jobs, progress);
  std::vector<GroupOutcome> outcomes(mine.size());  // slot k belongs to the worker running mine[k]
  parallel_for(mine.size(), options.jobs, [&](std::size_t k) {
    const auto start = std::chrono::steady_clock::now();
    outcomes[k] = run_group(spec, setups, groups[mine[k]], out);
    meter.finished(k, outcomes[k].label, outcomes[k].runs,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  });

  FamilyResult result;
  result.band_fractions = setups.pid.front().experiment.bands;
  for (GroupOutcome& o : outcomes) {  // tune groups come first, in plant order
    if (o.tuning) result.tunings.push_back(std::move(*o.tuning));
    for (FamilyRow& row : o.rows) result.rows.push_back(std::move(row));
  }
  order_rows(result.rows, plant_names(spec), family_configs(spec), spec.seeds);

  const ExperimentConfig& protocol = setups.pid.front().experiment;
  if (options.shard) {
    write_file_atomically((out / kShardFile).string(), shard_manifest(spec, shard, mine, result, protocol));
  } else {
    write_file_atomically((out / "results.json").string(), family_json(result));
    write_file_atomically((out / "family_table.md").string(), family_table(result, protocol.targets_kmh));
  }
  return result;
}

MergedFamily merge_family(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw MergeError("merge: no shard folders given");
  std::vector<ShardFolder> folders;
  for (const std::string& dir : shard_dirs) folders.push_back(read_shard(dir));
  const ShardFolder& first = folders.front();
  const auto text = [](const YAML::Node& node) { return YAML::Dump(node); };
  const auto differ = [&](const ShardFolder& f, const char* key) { return text(f.root[key]) != text(first.root[key]); };
  for (const ShardFolder& f : folders) {
    const std::string program = f.root["program"].as<std::string>();
    if (program != program_version()) {
      throw MergeError(f.dir + ": written by " + program + ", but this is " + program_version() +
                       ": merge shards with the program version that wrote them");
    }
    if (f.count != first.count) {
      throw MergeError(f.dir + ": shard " + std::to_string(f.index) + "/" + std::to_string(f.count) + ", but " +
                       first.dir + " is shard " + std::to_string(first.index) + "/" + std::to_string(first.count) +
                       ": the shard counts differ");
    }
    if (f.index < 1 || f.index > f.count) {
      throw MergeError(f.dir + ": shard " + std::to_string(f.index) + "/" + std::to_string(f.count) + " is out of range");
    }
    if (differ(f, "seeds")) {
      throw MergeError(f.dir + ": seeds " + seed_list(seeds_of(f.root)) + " differ from " + first.dir +
                       "'s seeds " + seed_list(seeds_of(first.root)));
    }
    if (differ(f, "family_hash")) {
      throw MergeError(f.dir + ": a different family file: " + f.root["family_file"].as<std::string>() +
                       " (fnv1a64 " + f.root["family_hash"].as<std::string>() + ") against " + first.dir + "'s " +
                       first.root["family_file"].as<std::string>() + " (fnv1a64 " +
                       first.root["family_hash"].as<std::string>() + ")");
    }
    if (differ(f, "inputs_hash")) {
      throw MergeError(f.dir + ": the files the family file names (plants, table, controller, protocols, "
                       "overlays) differ from " + first.dir + "'s (fnv1a64 " + f.root["inputs_hash"].as<std::string>() +
                       " against " + first.root["inputs_hash"].as<std::string>() + ")");
    }
  }
  // Each shard exactly once.
  std::vector<const ShardFolder*> by_index(static_cast<std::size_t>(first.count), nullptr);
  for (const ShardFolder& f : folders) {
    const ShardFolder*& slot = by_index[static_cast<std::size_t>(f.index - 1)];
    if (slot) {
      throw MergeError(f.dir + ": shard " + std::to_string(f.index) + "/" + std::to_string(f.count) +
                       " is already given as " + slot->dir);
    }
    slot = &f;
  }
  std::string missing;
  for (std::size_t k = 0; k < by_index.size(); ++k) {
    if (!by_index[k]) missing += (missing.empty() ? "" : ", ") + std::to_string(k + 1) + "/" + std::to_string(first.count);
  }
  if (!missing.empty()) throw MergeError("merge: shard " + missing + " missing (every shard of the family is needed)");
  const fs::path out(out_dir);
  for (const ShardFolder& f : folders) {
    if (fs::exists(out) && fs::equivalent(out, f.dir)) {
      throw MergeError(out_dir + ": is the shard folder " + f.dir + "; merge into another --out");
    }
  }

  MergedFamily merged;
  const YAML::Node& root = first.root;
  merged.result.band_fractions = doubles(root["band_fractions"]);
  merged.targets_kmh = doubles(root["targets_kmh"]);
  merged.never_s = root["never_s"].as<double>();
  std::vector<std::string> plants, configs;
  for (const auto& n : root["plants"]) plants.push_back(n.as<std::string>());
  for (const auto& n : root["configs"]) configs.push_back(n.as<std::string>());
  const std::vector<std::uint64_t> seeds = seeds_of(root);
  try {
    for (const ShardFolder& f : folders) {
      for (const auto& t : f.root["tunings"]) {
        FamilyTuning tuning;
        tuning.plant = t["plant"].as<std::string>();
        tuning.pid1.kp = t["pid1"][0].as<double>();
        tuning.pid1.ki = t["pid1"][1].as<double>();
        tuning.pid1.kd = t["pid1"][2].as<double>();
        tuning.pid2.kp = t["pid2"][0].as<double>();
        tuning.pid2.kd = t["pid2"][1].as<double>();
        tuning.pid2.t_delay_s = t["pid2"][2].as<double>();
        tuning.robot_time_s = t["robot_time_s"].as<double>();
        merged.result.tunings.push_back(std::move(tuning));
      }
      for (const auto& r : f.root["rows"]) {
        FamilyRow row;
        row.plant = r["plant"].as<std::string>();
        row.config = r["config"].as<std::string>();
        row.seed = r["seed"].as<std::uint64_t>();
        row.metrics.controller = r["controller"].as<std::string>();
        row.metrics.target_kmh = r["target_kmh"].as<double>();
        for (const auto& t : r["t_conv_s"]) row.metrics.t_conv_s.push_back(optional_double(t));
        row.metrics.overshoot_pct = r["overshoot_pct"].as<double>();
        row.metrics.rms_kmh = optional_double(r["rms_kmh"]);
        row.metrics.command_tv_deg = r["command_tv_deg"].as<double>();
        if (r["trust_closed_fraction"]) {
          row.metrics.trust_closed_fraction = r["trust_closed_fraction"].as<double>();
        }
        merged.result.rows.push_back(std::move(row));
      }
    }
  } catch (const YAML::Exception& e) {
    throw MergeError("merge: a shard.json row is malformed: " + std::string(e.what()));
  }
  // Shards hold their groups in start order; the whole family's order is plant, config, seed.
  std::stable_sort(merged.result.tunings.begin(), merged.result.tunings.end(),
                   [&](const FamilyTuning& a, const FamilyTuning& b) {
                     return index_of(plants, a.plant, "plant") < index_of(plants, b.plant, "plant");
                   });
  order_rows(merged.result.rows, plants, configs, seeds);

  // The shards' own files (tuned gains, DDC run folders) beside the merged results.
  fs::create_directories(out);
  for (const ShardFolder& f : folders) {
    for (const fs::directory_entry& entry : fs::directory_iterator(f.dir)) {
      if (entry.path().filename() == kShardFile) continue;
      fs::copy(entry.path(), out / entry.path().filename(),
               fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    }
  }
  write_file_atomically((out / "results.json").string(), family_json(merged.result));
  write_file_atomically((out / "family_table.md").string(), family_table(merged.result, merged.targets_kmh));
  return merged;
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
         << ", \"command_tv_deg\": " << format_result(r.metrics.command_tv_deg);
    if (r.metrics.trust_closed_fraction) {
      json << ", \"trust_closed_fraction\": " << format_result(*r.metrics.trust_closed_fraction);
    }
    json << "}";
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
    } else if (key.second.starts_with("ddc_") || key.second.starts_with("spc_") || key.second.starts_with("deepc_")) {
      robot = "exploration only";
    }
    md << " " << robot << " |\n";
  }
  md << "\nT_conv cells: median / worst over the seeds; never = some seed never converged.\n";
  md << family_bar_table(result, targets_kmh);
  return md.str();
}

}  // namespace ddc::experiment
