#pragma once
/// @file
/// Plant files (plain, or a variant naming a base and overrides), --set overrides, and the
/// joint-to-muscle table built from the nominal geometry.

#include <string>
#include <vector>

#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/plant/params.hpp"

namespace ddc::experiment {

/// Loads a plant file. A plain file is config/plant.yaml's format (plant::load_plant_params).
/// A variant file holds only
/// @code
/// base: ../plant.yaml          # relative to the variant's directory; may itself be a variant
/// set: {coms.inertia: 1.8, coms.delay: 0.7}
/// @endcode
/// so that no full copy of plant.yaml drifts away from it.
/// @throws plant::PlantConfigError naming the file, line and key (also for a base cycle).
plant::PlantParams load_plant_file(const std::string& path);

/// Applies `key=value` overrides in order (plant::apply_override).
/// @throws plant::PlantConfigError naming the bad argument or key.
void apply_overrides(plant::PlantParams& params, const std::vector<std::string>& key_values);

/// The table of nominal path lengths (plant::nominal_path_length_m) on a grid of @p step_deg
/// over the joint range [ankle.limit_min_deg, ankle.limit_max_deg], both ends included.
muscle::JointMuscleTable make_joint_muscle_table(const plant::PlantParams& params,
                                                 double step_deg = 1.0);

}  // namespace ddc::experiment
