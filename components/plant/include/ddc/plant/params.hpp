#pragma once
/// @file
/// Parameters of the simulated ankle, pedal and COMS-on-roller plant (DESIGN §6).
/// Every field is one key of config/plant.yaml ("section.key"); the YAML file documents each
/// with its unit and physical justification. Angles in the YAML and here are in degrees where
/// the name says `_deg`, otherwise SI units.

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ddc::plant {

/// Number of simulated muscles; index order everywhere: tibialis_anterior, soleus, gastrocnemius.
constexpr int kMuscleCount = 3;
/// Muscle names in index order (the joint-to-muscle table uses the same names and order).
constexpr std::array<std::string_view, kMuscleCount> kMuscleNames = {
    "tibialis_anterior", "soleus", "gastrocnemius"};

/// One value per muscle, in kMuscleNames order.
using PerMuscle = std::array<double, kMuscleCount>;

/// Thrown for a missing, unknown or physically impossible parameter; the message names the key,
/// the value and, when loaded from a file, "path:line".
class PlantConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SimParams {
  double dt = 0;                  ///< [s] fixed integration step
  double adapter_rate_hz = 0;     ///< [Hz] rate at which the (simulated) adapter sends muscle commands
  double can_rate_hz = 0;         ///< [Hz] wheel-speed CAN frame rate
};

struct AnkleParams {
  double inertia = 0;             ///< [kg m^2] foot about the ankle axis
  double damping = 0;             ///< [N m s/rad] viscous joint loss
  double coulomb = 0;             ///< [N m] joint Coulomb friction
  double coulomb_eps = 0;         ///< [rad/s] tanh smoothing velocity of the Coulomb term
  double limit_min_deg = 0;       ///< [deg] dorsiflexion stop
  double limit_max_deg = 0;       ///< [deg] plantar-flexion stop
  double limit_stiffness = 0;     ///< [N m/rad] stop spring
  double limit_damping = 0;       ///< [N m s/rad] stop damping (only while in the stop)
};

struct MuscleParams {
  PerMuscle sign{};               ///< +1: path lengthens with plantar flexion (dorsiflexor); -1: plantar flexor
  PerMuscle r0{};                 ///< [m] nominal moment arm at θ = 0
  PerMuscle r1{};                 ///< [m/rad] nominal moment-arm slope: r(θ) = r0 + r1 θ
  PerMuscle l0{};                 ///< [m] nominal path length at θ = 0
  PerMuscle pretension{};         ///< [m] the adapter winds this much shorter than the table length
  double k_wire = 0;              ///< [N/m] wire stiffness
  double c_wire = 0;              ///< [N s/m] wire damping
  double friction_h = 0;          ///< [-] routing friction: joint-side tension = T (1 ± h)
  double friction_len = 0;        ///< [m] wire sliding over which the friction direction reverses
  double t_max = 0;               ///< [N] winch tension limit (back-drives above it)
  double winch_tau = 0;           ///< [s] winch position-loop lag
  double winch_vmax = 0;          ///< [m/s] winch speed limit
  double motor_ambient_c = 0;     ///< [°C] winch-motor ambient temperature
  double motor_temp_rise_c = 0;   ///< [°C] steady temperature rise at continuous t_max
  double motor_thermal_tau = 0;   ///< [s] winding thermal time constant
};

struct BodyImageError {
  PerMuscle r_scale{};            ///< [-] true moment arm = nominal × (1 + r_scale)
  PerMuscle l_offset{};           ///< [m] true path length = nominal (with scaled arm) + l_offset
};

struct PedalParams {
  double contact_deg = 0;         ///< [deg] ankle angle where the sole meets the pad
  double pad_deg = 0;             ///< [deg] sole/pad compression before the pedal moves
  double travel_deg = 0;          ///< [deg] ankle rotation for full stroke
  double preload_nm = 0;          ///< [N m] return-spring preload at the ankle
  double stiffness_nm_per_rad = 0;///< [N m/rad] return-spring rate at the ankle
  double friction_nm = 0;         ///< [N m] pedal friction (hysteresis) at the ankle
  double friction_len_deg = 0;    ///< [deg] stroke over which pedal friction reverses
  double stop_stiffness = 0;      ///< [N m/rad] floor stop past full travel
  double stop_damping = 0;        ///< [N m s/rad] floor stop damping
  double aps_deadzone = 0;        ///< [-] stroke fraction the APS reports as 0
};

struct ComsParams {
  double torque_limit = 0;        ///< [N m] software torque limit at map = 1
  double map_deadzone = 0;        ///< [-] APS fraction with no torque demand
  double map_gamma = 0;           ///< [-] progressive accelerator map exponent
  double delay = 0;               ///< [s] transport delay APS → torque command
  double lag = 0;                 ///< [s] motor torque first-order lag
  double inertia = 0;             ///< [kg m^2] wheels + rollers at the motor axis
  double wheel_radius = 0;        ///< [m]
  double rolling_friction = 0;    ///< [N m] rolling + bearing resistance
  double viscous = 0;             ///< [N m s/rad] speed-proportional loss
  double governor_kmh = 0;        ///< [km/h] speed at which drive torque has faded to 0
  double governor_band_kmh = 0;   ///< [km/h] width of the governor fade
  double torque_rate_up = 0;      ///< [N m/s] tip-in ramp limit on rising torque
  double regen_torque = 0;        ///< [N m] regeneration at map zero
  double regen_fade_kmh = 0;      ///< [km/h] regen fades linearly to 0 below this speed
};

struct SensorParams {
  double speed_quant_kmh = 0;     ///< [km/h] CAN speed resolution
  double speed_noise_kmh = 0;     ///< [km/h] rms speed noise
  double speed_avg_s = 0;         ///< [s] ECU moving-average window
  double speed_min_kmh = 0;       ///< [km/h] reported as 0 below this
  int encoder_bits = 0;           ///< [bit] joint encoder resolution over 360°
  double encoder_noise_deg = 0;   ///< [deg] rms encoder noise
  double tension_noise_n = 0;     ///< [N] rms load-cell noise
};

/// Every key of config/plant.yaml. The file is the only source of values: the zero
/// initializers here are not defaults, load_plant_params() fills every field.
struct PlantParams {
  SimParams sim;
  AnkleParams ankle;
  MuscleParams muscles;
  BodyImageError body_image_error;
  PedalParams pedal;
  ComsParams coms;
  SensorParams sensors;
};

/// Loads and validates a plant file. Every key must be present exactly once; unknown keys,
/// non-numbers, non-finite values and physically impossible values (see config/plant.yaml) are
/// rejected with a PlantConfigError "path:line: key = value: reason".
PlantParams load_plant_params(const std::string& path);

/// Sets one key from text, as `--set key=value` would: `apply_override(p, "coms.delay", "0.6")`.
/// Per-muscle keys take a YAML list ("[0,0,0]") or one element by index ("muscles.r0[1]").
/// The whole parameter set is revalidated. Unknown key / bad value → PlantConfigError naming it.
void apply_override(PlantParams& params, const std::string& key, const std::string& value);

/// Checks every range and cross-key constraint (also run by load and apply_override).
/// @throws PlantConfigError naming the offending key(s); `source` prefixes the message.
void validate(const PlantParams& params, std::string_view source = "plant parameters");

}  // namespace ddc::plant
