#include "ddc/plant/geometry.hpp"

#include <numbers>
#include <stdexcept>
#include <string>

namespace ddc::plant {
namespace {

std::size_t checked_index(int muscle) {
  if (muscle < 0 || muscle >= kMuscleCount) {
    throw std::out_of_range("muscle index " + std::to_string(muscle) + " not in [0, " +
                            std::to_string(kMuscleCount) + ")");
  }
  return static_cast<std::size_t>(muscle);
}

}  // namespace

MuscleGeometry nominal_geometry(const PlantParams& params, int muscle) {
  const std::size_t k = checked_index(muscle);
  const MuscleParams& m = params.muscles;
  return MuscleGeometry{m.sign[k], m.r0[k], m.r1[k], m.l0[k]};
}

MuscleGeometry true_geometry(const PlantParams& params, int muscle) {
  const std::size_t k = checked_index(muscle);
  MuscleGeometry g = nominal_geometry(params, muscle);
  const double scale = 1.0 + params.body_image_error.r_scale[k];
  g.r0_m *= scale;
  g.r1_m *= scale;
  g.l0_m += params.body_image_error.l_offset[k];
  return g;
}

double nominal_path_length_m(const PlantParams& params, int muscle, double ankle_deg) {
  return nominal_geometry(params, muscle).path_length_m(ankle_deg * std::numbers::pi / 180.0);
}

}  // namespace ddc::plant
