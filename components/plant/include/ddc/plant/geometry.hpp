#pragma once
/// @file
/// Muscle path geometry about the ankle pitch axis (θ in rad, + = plantar flexion).
///
/// Moment arm r(θ) = r0 + r1 θ (> 0, a magnitude); the path length integrates it with the
/// muscle's sign: l(θ) = l0 + s (r0 θ + r1 θ²/2), s = +1 for a dorsiflexor (lengthens with
/// plantar flexion). By virtual work a wire tension T > 0 puts τ = −(dl/dθ) T = −s r(θ) T on
/// the ankle.

#include "ddc/plant/params.hpp"

namespace ddc::plant {

/// One muscle's path, nominal or true.
struct MuscleGeometry {
  double sign = 1;  ///< +1 dorsiflexor, −1 plantar flexor
  double r0_m = 0;  ///< moment arm at θ = 0 [m]
  double r1_m = 0;  ///< moment-arm slope [m/rad]
  double l0_m = 0;  ///< path length at θ = 0 [m]

  /// Moment arm magnitude [m] at θ [rad].
  double moment_arm_m(double angle_rad) const { return r0_m + r1_m * angle_rad; }
  /// dl/dθ [m/rad] at θ [rad].
  double length_slope_m(double angle_rad) const { return sign * moment_arm_m(angle_rad); }
  /// Path length [m] at θ [rad].
  double path_length_m(double angle_rad) const {
    return l0_m + sign * angle_rad * (r0_m + 0.5 * r1_m * angle_rad);
  }
};

/// The geometry the joint-to-muscle table is built from (muscles.* only).
MuscleGeometry nominal_geometry(const PlantParams& params, int muscle);
/// The plant's real geometry: nominal arm × (1 + r_scale), length + l_offset.
MuscleGeometry true_geometry(const PlantParams& params, int muscle);

/// Nominal path length [m] of muscle `muscle` (0..kMuscleCount−1) at `ankle_deg` — what
/// `ddc_experiment make-table` tabulates. @throws std::out_of_range for a bad index.
double nominal_path_length_m(const PlantParams& params, int muscle, double ankle_deg);

}  // namespace ddc::plant
