#include "ddc/experiment/plant_setup.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "ddc/plant/geometry.hpp"

namespace ddc::experiment {
namespace {

std::string where(const std::string& path, const YAML::Node& node) {
  return path + ":" + std::to_string(node.Mark().line + 1);
}

plant::PlantParams load_plant_file(const std::string& path, std::set<std::string>& visiting) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw plant::PlantConfigError(path + ": cannot open plant file");
  } catch (const YAML::Exception& e) {
    throw plant::PlantConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap() || !root["base"]) return plant::load_plant_params(path);

  // A variant: base + set, nothing else.
  for (const auto& entry : root) {
    const std::string key = entry.first.as<std::string>();
    if (key != "base" && key != "set") {
      throw plant::PlantConfigError(where(path, entry.first) + ": " + key +
                                    ": unknown key in a variant plant file (only base, set)");
    }
  }
  const YAML::Node base_node = root["base"];
  if (!base_node.IsScalar()) {
    throw plant::PlantConfigError(where(path, base_node) + ": base: must be a file name");
  }
  const std::filesystem::path base_path =
      std::filesystem::path(path).parent_path() / base_node.as<std::string>();
  const std::string canonical = std::filesystem::weakly_canonical(base_path).string();
  if (!visiting.insert(canonical).second) {
    throw plant::PlantConfigError(where(path, base_node) + ": base: " + base_path.string() +
                                  ": variant files form a cycle");
  }
  plant::PlantParams params = load_plant_file(base_path.string(), visiting);

  const YAML::Node set = root["set"];
  if (set && !set.IsNull()) {
    if (!set.IsMap()) {
      throw plant::PlantConfigError(where(path, set) + ": set: must be a map of key: value");
    }
    for (const auto& entry : set) {
      const std::string key = entry.first.as<std::string>();
      // Per-muscle values are flow lists; apply_override parses the YAML text.
      YAML::Emitter text;
      text << YAML::Flow << entry.second;
      try {
        plant::apply_override(params, key, text.c_str());
      } catch (const plant::PlantConfigError& e) {
        throw plant::PlantConfigError(where(path, entry.first) + ": " + e.what());
      }
    }
  }
  return params;
}

}  // namespace

plant::PlantParams load_plant_file(const std::string& path) {
  std::set<std::string> visiting{std::filesystem::weakly_canonical(path).string()};
  return load_plant_file(path, visiting);
}

void apply_overrides(plant::PlantParams& params, const std::vector<std::string>& key_values) {
  for (const std::string& argument : key_values) {
    const std::size_t eq = argument.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw plant::PlantConfigError("--set " + argument + ": expected key=value");
    }
    try {
      plant::apply_override(params, argument.substr(0, eq), argument.substr(eq + 1));
    } catch (const plant::PlantConfigError& e) {
      throw plant::PlantConfigError("--set " + argument + ": " + e.what());
    }
  }
}

muscle::JointMuscleTable make_joint_muscle_table(const plant::PlantParams& params,
                                                 double step_deg) {
  const double lo = params.ankle.limit_min_deg;
  const double hi = params.ankle.limit_max_deg;
  if (!(step_deg > 0) || !(hi > lo)) {
    throw plant::PlantConfigError("make-table: step " + std::to_string(step_deg) +
                                  " deg over [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                  "] deg: need step > 0 and a non-empty range");
  }
  const int intervals = static_cast<int>(std::ceil((hi - lo) / step_deg - 1e-9));
  std::vector<double> angles_deg;
  std::vector<std::vector<double>> lengths_m;
  for (int i = 0; i <= intervals; ++i) {
    // The last row sits exactly on the upper limit even if the step does not divide the range.
    const double angle = i == intervals ? hi : lo + i * step_deg;
    angles_deg.push_back(angle);
    std::vector<double> row;
    for (int m = 0; m < plant::kMuscleCount; ++m) {
      row.push_back(plant::nominal_path_length_m(params, m, angle));
    }
    lengths_m.push_back(std::move(row));
  }
  return muscle::JointMuscleTable(
      std::vector<std::string>(plant::kMuscleNames.begin(), plant::kMuscleNames.end()),
      std::move(angles_deg), std::move(lengths_m));
}

}  // namespace ddc::experiment
