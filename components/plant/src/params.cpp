#include "ddc/plant/params.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <variant>
#include <vector>

#include "ddc/plant/geometry.hpp"

namespace ddc::plant {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Allowed interval of a value; open or closed at each end.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = true;
  bool hi_open = true;

  bool contains(double v) const {
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  std::string describe() const {
    std::ostringstream s;
    if (hi == kInf) {
      s << "must be " << (lo_open ? "> " : ">= ") << lo;
    } else {
      s << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    }
    return s.str();
  }
};

constexpr Range kAny{};
constexpr Range kPositive{0, kInf, true, true};
constexpr Range kNonNegative{0, kInf, false, true};
constexpr Range kFraction{0, 1, false, true};  // [0, 1)

using FieldRef = std::variant<double*, int*, PerMuscle*>;

/// One key of the plant file: where it lives in PlantParams and which values are possible.
struct Field {
  std::string_view key;
  FieldRef (*ref)(PlantParams&);
  Range range;
};

// The one list of keys: load, override and validation all walk it.
const std::vector<Field>& fields() {
  static const std::vector<Field> table = {
      {"sim.dt", [](PlantParams& p) -> FieldRef { return &p.sim.dt; }, kPositive},
      {"sim.adapter_rate_hz", [](PlantParams& p) -> FieldRef { return &p.sim.adapter_rate_hz; }, kPositive},
      {"sim.can_rate_hz", [](PlantParams& p) -> FieldRef { return &p.sim.can_rate_hz; }, kPositive},

      {"ankle.inertia", [](PlantParams& p) -> FieldRef { return &p.ankle.inertia; }, kPositive},
      {"ankle.damping", [](PlantParams& p) -> FieldRef { return &p.ankle.damping; }, kNonNegative},
      {"ankle.coulomb", [](PlantParams& p) -> FieldRef { return &p.ankle.coulomb; }, kNonNegative},
      {"ankle.coulomb_eps", [](PlantParams& p) -> FieldRef { return &p.ankle.coulomb_eps; }, kPositive},
      {"ankle.limit_min_deg", [](PlantParams& p) -> FieldRef { return &p.ankle.limit_min_deg; }, {-90, 90, false, false}},
      {"ankle.limit_max_deg", [](PlantParams& p) -> FieldRef { return &p.ankle.limit_max_deg; }, {-90, 90, false, false}},
      {"ankle.limit_stiffness", [](PlantParams& p) -> FieldRef { return &p.ankle.limit_stiffness; }, kPositive},
      {"ankle.limit_damping", [](PlantParams& p) -> FieldRef { return &p.ankle.limit_damping; }, kNonNegative},

      {"muscles.sign", [](PlantParams& p) -> FieldRef { return &p.muscles.sign; }, {-1, 1, false, false}},
      {"muscles.r0", [](PlantParams& p) -> FieldRef { return &p.muscles.r0; }, kPositive},
      {"muscles.r1", [](PlantParams& p) -> FieldRef { return &p.muscles.r1; }, kAny},
      {"muscles.l0", [](PlantParams& p) -> FieldRef { return &p.muscles.l0; }, kPositive},
      {"muscles.pretension", [](PlantParams& p) -> FieldRef { return &p.muscles.pretension; }, kPositive},
      {"muscles.k_wire", [](PlantParams& p) -> FieldRef { return &p.muscles.k_wire; }, kPositive},
      {"muscles.c_wire", [](PlantParams& p) -> FieldRef { return &p.muscles.c_wire; }, kNonNegative},
      {"muscles.friction_h", [](PlantParams& p) -> FieldRef { return &p.muscles.friction_h; }, kFraction},
      {"muscles.friction_len", [](PlantParams& p) -> FieldRef { return &p.muscles.friction_len; }, kPositive},
      {"muscles.t_max", [](PlantParams& p) -> FieldRef { return &p.muscles.t_max; }, kPositive},
      {"muscles.winch_tau", [](PlantParams& p) -> FieldRef { return &p.muscles.winch_tau; }, kPositive},
      {"muscles.winch_vmax", [](PlantParams& p) -> FieldRef { return &p.muscles.winch_vmax; }, kPositive},
      {"muscles.motor_ambient_c", [](PlantParams& p) -> FieldRef { return &p.muscles.motor_ambient_c; }, {-40, 100, false, false}},
      {"muscles.motor_temp_rise_c", [](PlantParams& p) -> FieldRef { return &p.muscles.motor_temp_rise_c; }, kNonNegative},
      {"muscles.motor_thermal_tau", [](PlantParams& p) -> FieldRef { return &p.muscles.motor_thermal_tau; }, kPositive},

      {"body_image_error.r_scale", [](PlantParams& p) -> FieldRef { return &p.body_image_error.r_scale; }, {-0.5, 0.5, false, false}},
      {"body_image_error.l_offset", [](PlantParams& p) -> FieldRef { return &p.body_image_error.l_offset; }, {-0.05, 0.05, false, false}},

      {"pedal.contact_deg", [](PlantParams& p) -> FieldRef { return &p.pedal.contact_deg; }, kAny},
      {"pedal.pad_deg", [](PlantParams& p) -> FieldRef { return &p.pedal.pad_deg; }, kPositive},
      {"pedal.travel_deg", [](PlantParams& p) -> FieldRef { return &p.pedal.travel_deg; }, kPositive},
      {"pedal.preload_nm", [](PlantParams& p) -> FieldRef { return &p.pedal.preload_nm; }, kNonNegative},
      {"pedal.stiffness_nm_per_rad", [](PlantParams& p) -> FieldRef { return &p.pedal.stiffness_nm_per_rad; }, kPositive},
      {"pedal.friction_nm", [](PlantParams& p) -> FieldRef { return &p.pedal.friction_nm; }, kNonNegative},
      {"pedal.friction_len_deg", [](PlantParams& p) -> FieldRef { return &p.pedal.friction_len_deg; }, kPositive},
      {"pedal.stop_stiffness", [](PlantParams& p) -> FieldRef { return &p.pedal.stop_stiffness; }, kPositive},
      {"pedal.stop_damping", [](PlantParams& p) -> FieldRef { return &p.pedal.stop_damping; }, kNonNegative},
      {"pedal.aps_deadzone", [](PlantParams& p) -> FieldRef { return &p.pedal.aps_deadzone; }, kFraction},

      {"coms.torque_limit", [](PlantParams& p) -> FieldRef { return &p.coms.torque_limit; }, kPositive},
      {"coms.map_deadzone", [](PlantParams& p) -> FieldRef { return &p.coms.map_deadzone; }, kFraction},
      {"coms.map_gamma", [](PlantParams& p) -> FieldRef { return &p.coms.map_gamma; }, kPositive},
      {"coms.delay", [](PlantParams& p) -> FieldRef { return &p.coms.delay; }, {0, 10, false, false}},
      {"coms.lag", [](PlantParams& p) -> FieldRef { return &p.coms.lag; }, kPositive},
      {"coms.inertia", [](PlantParams& p) -> FieldRef { return &p.coms.inertia; }, kPositive},
      {"coms.wheel_radius", [](PlantParams& p) -> FieldRef { return &p.coms.wheel_radius; }, kPositive},
      {"coms.rolling_friction", [](PlantParams& p) -> FieldRef { return &p.coms.rolling_friction; }, kNonNegative},
      {"coms.viscous", [](PlantParams& p) -> FieldRef { return &p.coms.viscous; }, kPositive},
      {"coms.governor_kmh", [](PlantParams& p) -> FieldRef { return &p.coms.governor_kmh; }, kPositive},
      {"coms.governor_band_kmh", [](PlantParams& p) -> FieldRef { return &p.coms.governor_band_kmh; }, kPositive},
      {"coms.torque_rate_up", [](PlantParams& p) -> FieldRef { return &p.coms.torque_rate_up; }, kPositive},
      {"coms.regen_torque", [](PlantParams& p) -> FieldRef { return &p.coms.regen_torque; }, kNonNegative},
      {"coms.regen_fade_kmh", [](PlantParams& p) -> FieldRef { return &p.coms.regen_fade_kmh; }, kPositive},

      {"sensors.speed_quant_kmh", [](PlantParams& p) -> FieldRef { return &p.sensors.speed_quant_kmh; }, kPositive},
      {"sensors.speed_noise_kmh", [](PlantParams& p) -> FieldRef { return &p.sensors.speed_noise_kmh; }, kNonNegative},
      {"sensors.speed_avg_s", [](PlantParams& p) -> FieldRef { return &p.sensors.speed_avg_s; }, kPositive},
      {"sensors.speed_min_kmh", [](PlantParams& p) -> FieldRef { return &p.sensors.speed_min_kmh; }, kNonNegative},
      {"sensors.encoder_bits", [](PlantParams& p) -> FieldRef { return &p.sensors.encoder_bits; }, {1, 24, false, false}},
      {"sensors.encoder_noise_deg", [](PlantParams& p) -> FieldRef { return &p.sensors.encoder_noise_deg; }, kNonNegative},
      {"sensors.tension_noise_n", [](PlantParams& p) -> FieldRef { return &p.sensors.tension_noise_n; }, kNonNegative},
  };
  return table;
}

const Field* find_field(std::string_view key) {
  for (const Field& f : fields()) {
    if (f.key == key) return &f;
  }
  return nullptr;
}

std::string format_value(double v) {
  std::ostringstream s;
  s.precision(std::numeric_limits<double>::max_digits10);
  s << v;
  return s.str();
}

/// "where: " or nothing when there is no location (an override names its key itself).
std::string prefix(const std::string& where) { return where.empty() ? std::string() : where + ": "; }

/// Maps a key to the text that locates it ("config/plant.yaml:12"; empty for an override).
using Locator = std::function<std::string(std::string_view key)>;

[[noreturn]] void fail(const Locator& where, std::string_view key, const std::string& what) {
  throw PlantConfigError(prefix(where(key)) + std::string(key) + what);
}

void check_range(const Field& f, PlantParams& p, const Locator& where) {
  auto check_one = [&](double v, const std::string& name) {
    if (!std::isfinite(v) || !f.range.contains(v)) {
      throw PlantConfigError(prefix(where(f.key)) + name + " = " + format_value(v) + ": " +
                             (std::isfinite(v) ? f.range.describe() : "must be finite"));
    }
  };
  const FieldRef ref = f.ref(p);
  if (auto* d = std::get_if<double*>(&ref)) {
    check_one(**d, std::string(f.key));
  } else if (auto* i = std::get_if<int*>(&ref)) {
    check_one(static_cast<double>(**i), std::string(f.key));
  } else {
    const PerMuscle& arr = *std::get<PerMuscle*>(ref);
    for (std::size_t k = 0; k < arr.size(); ++k) {
      check_one(arr[k], std::string(f.key) + "[" + std::to_string(k) + "]");
    }
  }
}

/// Semi-implicit Euler on the ankle is stable for ω dt < 2 and b dt / I < 2 (each alone).
/// Require ω dt < 0.5 (a 4× margin, frequency error < 1 %) and b dt / I < 1 (velocity decays
/// without sign flips), for the stiffest and most damped case: all wires taut at full routing
/// friction, in a joint stop and on the pedal floor stop, the Coulomb term at its steepest.
void check_integration_stability(const PlantParams& p, const Locator& where) {
  const double range_rad[2] = {p.ankle.limit_min_deg * kDegToRad, p.ankle.limit_max_deg * kDegToRad};
  double k_max = p.ankle.limit_stiffness + p.pedal.stop_stiffness +
                 p.pedal.preload_nm / (p.pedal.pad_deg * kDegToRad);
  double b_max = p.ankle.damping + p.ankle.coulomb / p.ankle.coulomb_eps +
                 std::max(p.ankle.limit_damping, p.pedal.stop_damping);
  double r_sq_max = 0;
  for (int k = 0; k < kMuscleCount; ++k) {
    const MuscleGeometry g = true_geometry(p, k);
    const double r = std::max(std::abs(g.moment_arm_m(range_rad[0])), std::abs(g.moment_arm_m(range_rad[1])));
    r_sq_max += r * r;
  }
  k_max += p.muscles.k_wire * r_sq_max * (1 + p.muscles.friction_h);
  b_max += p.muscles.c_wire * r_sq_max * (1 + p.muscles.friction_h);
  const double omega_dt = std::sqrt(k_max / p.ankle.inertia) * p.sim.dt;
  const double damping_dt = b_max * p.sim.dt / p.ankle.inertia;
  if (omega_dt >= 0.5 || damping_dt >= 1.0) {
    fail(where, "sim.dt",
         " = " + format_value(p.sim.dt) + ": too coarse for the stiffest ankle mode (omega*dt = " +
             format_value(omega_dt) + ", b*dt/I = " + format_value(damping_dt) +
             "; need < 0.5 and < 1 for semi-implicit Euler)");
  }
}

void validate_with(const PlantParams& params, const Locator& where) {
  PlantParams p = params;  // fields() hands out mutable references; never touch the caller's
  for (const Field& f : fields()) check_range(f, p, where);

  for (std::size_t k = 0; k < kMuscleCount; ++k) {
    if (p.muscles.sign[k] != 1.0 && p.muscles.sign[k] != -1.0) {
      fail(where, "muscles.sign", "[" + std::to_string(k) + "] = " + format_value(p.muscles.sign[k]) +
                                      ": must be +1 (dorsiflexor) or -1 (plantar flexor)");
    }
  }
  const auto plantar = std::count(p.muscles.sign.begin(), p.muscles.sign.end(), -1.0);
  if (plantar == 0 || plantar == kMuscleCount) {
    fail(where, "muscles.sign", ": needs at least one dorsiflexor (+1) and one plantar flexor (-1) "
                                "to hold the ankle antagonistically");
  }
  if (p.ankle.limit_min_deg >= p.ankle.limit_max_deg) {
    fail(where, "ankle.limit_min_deg",
         " = " + format_value(p.ankle.limit_min_deg) + ": must be < ankle.limit_max_deg = " +
             format_value(p.ankle.limit_max_deg));
  }
  for (int k = 0; k < kMuscleCount; ++k) {
    const MuscleGeometry g = true_geometry(p, k);
    for (double deg : {p.ankle.limit_min_deg, p.ankle.limit_max_deg}) {
      if (g.moment_arm_m(deg * kDegToRad) <= 0) {
        fail(where, "muscles.r1",
             "[" + std::to_string(k) + "] = " + format_value(p.muscles.r1[static_cast<std::size_t>(k)]) +
                 ": moment arm of " + std::string(kMuscleNames[static_cast<std::size_t>(k)]) +
                 " reaches <= 0 at " + format_value(deg) + " deg");
      }
    }
  }
  const double pedal_end_deg = p.pedal.contact_deg + p.pedal.pad_deg + p.pedal.travel_deg;
  if (p.pedal.contact_deg <= p.ankle.limit_min_deg || pedal_end_deg >= p.ankle.limit_max_deg) {
    fail(where, "pedal.contact_deg",
         " = " + format_value(p.pedal.contact_deg) + ": contact .. contact + pad + travel = " +
             format_value(pedal_end_deg) + " deg must lie inside the ankle range (" +
             format_value(p.ankle.limit_min_deg) + ", " + format_value(p.ankle.limit_max_deg) + ")");
  }
  if (p.pedal.friction_nm > p.pedal.preload_nm) {
    // Friction larger than the preload would hold a released pedal down at partial stroke.
    fail(where, "pedal.friction_nm",
         " = " + format_value(p.pedal.friction_nm) + ": must be <= pedal.preload_nm = " +
             format_value(p.pedal.preload_nm) + " so the pedal returns");
  }
  if (p.coms.governor_band_kmh > p.coms.governor_kmh) {
    fail(where, "coms.governor_band_kmh",
         " = " + format_value(p.coms.governor_band_kmh) + ": must be <= coms.governor_kmh = " +
             format_value(p.coms.governor_kmh));
  }
  const double rate_limit_hz = 1.0 / p.sim.dt;
  for (std::string_view key : {"sim.can_rate_hz", "sim.adapter_rate_hz"}) {
    const double rate = key == "sim.can_rate_hz" ? p.sim.can_rate_hz : p.sim.adapter_rate_hz;
    if (rate > rate_limit_hz) {
      fail(where, key, " = " + format_value(rate) + ": must be <= 1/sim.dt = " + format_value(rate_limit_hz));
    }
  }
  if (p.sensors.speed_avg_s < p.sim.dt) {
    fail(where, "sensors.speed_avg_s",
         " = " + format_value(p.sensors.speed_avg_s) + ": must be >= sim.dt = " + format_value(p.sim.dt));
  }
  check_integration_stability(p, where);
}

// ---- YAML -------------------------------------------------------------------------------

std::string line_of(const std::string& path, const YAML::Node& node) {
  return path + ":" + std::to_string(node.Mark().line + 1);
}

double parse_double(const YAML::Node& node, const std::string& where, std::string_view key) {
  if (!node.IsScalar()) {
    throw PlantConfigError(prefix(where) + std::string(key) + ": expected a number");
  }
  double v = 0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw PlantConfigError(prefix(where) + std::string(key) + " = '" + node.Scalar() + "': not a number");
  }
  if (!std::isfinite(v)) {
    throw PlantConfigError(prefix(where) + std::string(key) + " = " + node.Scalar() + ": must be finite");
  }
  return v;
}

/// Writes `node` into the field; `index` >= 0 sets one element of a per-muscle field.
void assign(const Field& f, PlantParams& p, const YAML::Node& node, const std::string& where, int index = -1) {
  const FieldRef ref = f.ref(p);
  if (auto* d = std::get_if<double*>(&ref)) {
    if (index >= 0) throw PlantConfigError(prefix(where) + std::string(f.key) + " is not a per-muscle list");
    **d = parse_double(node, where, f.key);
  } else if (auto* i = std::get_if<int*>(&ref)) {
    if (index >= 0) throw PlantConfigError(prefix(where) + std::string(f.key) + " is not a per-muscle list");
    const double v = parse_double(node, where, f.key);
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      throw PlantConfigError(prefix(where) + std::string(f.key) + " = " + node.Scalar() + ": must be an integer");
    }
    **i = static_cast<int>(v);
  } else {
    PerMuscle& arr = *std::get<PerMuscle*>(ref);
    if (index >= 0) {
      if (index >= kMuscleCount) {
        throw PlantConfigError(prefix(where) + std::string(f.key) + "[" + std::to_string(index) +
                               "]: index must be < " + std::to_string(kMuscleCount));
      }
      arr[static_cast<std::size_t>(index)] = parse_double(node, where, f.key);
      return;
    }
    if (!node.IsSequence() || node.size() != kMuscleCount) {
      throw PlantConfigError(prefix(where) + std::string(f.key) + ": expected a list of " +
                             std::to_string(kMuscleCount) +
                             " values (tibialis_anterior, soleus, gastrocnemius)");
    }
    for (std::size_t k = 0; k < arr.size(); ++k) {
      arr[k] = parse_double(node[k], where, std::string(f.key) + "[" + std::to_string(k) + "]");
    }
  }
}

}  // namespace

void validate(const PlantParams& params, std::string_view source) {
  const std::string src(source);
  validate_with(params, [&](std::string_view) { return src; });
}

PlantParams load_plant_params(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw PlantConfigError(path + ": cannot open plant parameter file");
  } catch (const YAML::ParserException& e) {
    throw PlantConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw PlantConfigError(path + ": expected a mapping of sections (sim, ankle, ...)");

  PlantParams params;
  std::map<std::string, std::string, std::less<>> key_lines;   // key → "path:line"
  std::map<std::string, std::string, std::less<>> section_lines;
  for (const auto& section : root) {
    const std::string name = section.first.Scalar();
    const std::string section_where = line_of(path, section.first);
    if (!section_lines.emplace(name, section_where).second) {
      throw PlantConfigError(section_where + ": duplicate section '" + name + "'");
    }
    if (!section.second.IsMap()) {
      throw PlantConfigError(section_where + ": section '" + name + "' must be a mapping");
    }
    for (const auto& entry : section.second) {
      const std::string key = name + "." + entry.first.Scalar();
      const std::string where = line_of(path, entry.first);
      const Field* f = find_field(key);
      if (f == nullptr) throw PlantConfigError(where + ": unknown key '" + key + "'");
      if (!key_lines.emplace(key, where).second) {
        throw PlantConfigError(where + ": duplicate key '" + key + "'");
      }
      assign(*f, params, entry.second, where);
    }
  }
  for (const Field& f : fields()) {
    if (key_lines.find(f.key) != key_lines.end()) continue;
    const std::string section(f.key.substr(0, f.key.find('.')));
    const auto s = section_lines.find(section);
    throw PlantConfigError((s != section_lines.end() ? s->second : path) + ": missing key '" +
                           std::string(f.key) + "'");
  }
  validate_with(params, [&](std::string_view key) {
    const auto it = key_lines.find(key);
    return it != key_lines.end() ? it->second : path;
  });
  return params;
}

void apply_override(PlantParams& params, const std::string& key, const std::string& value) {
  const std::string where;  // the caller names the argument; messages name the key and value
  std::string base = key;
  int index = -1;
  if (const auto open = key.find('['); open != std::string::npos) {
    const auto close = key.find(']', open);
    const std::string digits = key.substr(open + 1, close == std::string::npos ? 0 : close - open - 1);
    if (close != key.size() - 1 || digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
      throw PlantConfigError("'" + key + "': malformed key (expected section.name or section.name[index])");
    }
    base = key.substr(0, open);
    index = std::stoi(digits);
  }
  const Field* f = find_field(base);
  if (f == nullptr) throw PlantConfigError("unknown plant parameter '" + base + "'");
  YAML::Node node;
  try {
    node = YAML::Load(value);
  } catch (const YAML::Exception&) {
    throw PlantConfigError(key + " = '" + value + "': not a number or a list");
  }
  PlantParams updated = params;  // strong guarantee: params change only if the result is valid
  assign(*f, updated, node, where, index);
  validate_with(updated, [&](std::string_view) { return where; });
  params = updated;
}

}  // namespace ddc::plant
