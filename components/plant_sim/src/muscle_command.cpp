#include "ddc/plant_sim/muscle_command.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace ddc::plant_sim {

std::optional<std::string> match_muscle_command(std::span<const std::string> names, std::span<const double> lengths_m,
                                                plant::PerMuscle& out) {
  if (names.size() != lengths_m.size()) {
    return std::to_string(names.size()) + " names but " + std::to_string(lengths_m.size()) + " lengths";
  }
  plant::PerMuscle ordered{};
  std::array<bool, plant::kMuscleCount> seen{};
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(plant::kMuscleNames.begin(), plant::kMuscleNames.end(), names[i]);
    if (it == plant::kMuscleNames.end()) return "unknown muscle '" + names[i] + "'";
    const auto k = static_cast<std::size_t>(it - plant::kMuscleNames.begin());
    if (seen[k]) return "muscle '" + names[i] + "' given twice";
    const double length = lengths_m[i];
    if (!std::isfinite(length) || length <= 0) {
      std::ostringstream s;
      s << names[i] << ": length " << length << " m is not a finite length > 0";
      return s.str();
    }
    seen[k] = true;
    ordered[k] = length;
  }
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (!seen[k]) return "missing " + std::string(plant::kMuscleNames[k]);
  }
  out = ordered;
  return std::nullopt;
}

}  // namespace ddc::plant_sim
