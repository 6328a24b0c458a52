#include "ddc/controller/controller_params.hpp"

#include <cstdint>
#include <limits>
#include <string_view>
#include <utility>
#include <vector>

#include "ddc/controller/mode.hpp"
#include "ddc/core/parameter_file.hpp"

namespace ddc::controller {
namespace {

// Parameter ranges must be finite (ROS 2); gains have no physical upper bound, so "≥ 0" is
// expressed with a bound far above any sensible gain.
constexpr double kNoUpperBound = 1e6;

/// Where the helpers below read a parameter, and the same store if they are to declare it
/// first (null: only read, it was declared before, e.g. in a node's constructor). Every helper
/// returns the parameter's current value.
struct Target {
  const core::ParameterStore& store;
  core::ParameterStore* declaring;

  static Target declare(core::ParameterStore& s) { return {s, &s}; }
  static Target read(const core::ParameterStore& s) { return {s, nullptr}; }
};

/// Declares a double in [from, to] and returns its value.
double declare_double(Target target, std::string name, double default_value,
                      double from, double to, std::string description) {
  if (target.declaring == nullptr) return target.store.get_as<double>(name);
  core::ParameterStore& store = *target.declaring;
  core::ParameterDescriptor descriptor;
  descriptor.name = std::move(name);
  descriptor.type = core::ParameterType::Double;
  descriptor.description = std::move(description);
  descriptor.floating_point_range = core::FloatingPointRange{from, to, 0.0};
  const std::string key = descriptor.name;
  store.declare(std::move(descriptor), default_value);
  return store.get_as<double>(key);
}

std::int64_t declare_integer(Target target, std::string name,
                             std::int64_t default_value, std::int64_t from, std::int64_t to,
                             std::string description) {
  if (target.declaring == nullptr) return target.store.get_as<std::int64_t>(name);
  core::ParameterStore& store = *target.declaring;
  core::ParameterDescriptor descriptor;
  descriptor.name = std::move(name);
  descriptor.type = core::ParameterType::Integer;
  descriptor.description = std::move(description);
  descriptor.integer_range = core::IntegerRange{from, to, 0};
  const std::string key = descriptor.name;
  store.declare(std::move(descriptor), default_value);
  return store.get_as<std::int64_t>(key);
}

bool declare_bool(Target target, std::string name, bool default_value,
                  std::string description) {
  if (target.declaring == nullptr) return target.store.get_as<bool>(name);
  core::ParameterStore& store = *target.declaring;
  core::ParameterDescriptor descriptor;
  descriptor.name = std::move(name);
  descriptor.type = core::ParameterType::Bool;
  descriptor.description = std::move(description);
  const std::string key = descriptor.name;
  store.declare(std::move(descriptor), default_value);
  return store.get_as<bool>(key);
}

/// Declares a double array with every element in [from, to] and returns its value.
std::vector<double> declare_doubles(Target target, std::string name, std::vector<double> default_value,
                                    double from, double to, std::string description) {
  if (target.declaring == nullptr) return target.store.get_as<std::vector<double>>(name);
  core::ParameterStore& store = *target.declaring;
  core::ParameterDescriptor descriptor;
  descriptor.name = std::move(name);
  descriptor.type = core::ParameterType::DoubleArray;
  descriptor.description = std::move(description);
  descriptor.floating_point_range = core::FloatingPointRange{from, to, 0.0};
  const std::string key = descriptor.name;
  store.declare(std::move(descriptor), std::move(default_value));
  return store.get_as<std::vector<double>>(key);
}

int declare_count(Target store, std::string name, int default_value,
                  std::string description) {
  return static_cast<int>(declare_integer(store, std::move(name), default_value, 1, 100000,
                                          std::move(description)));
}

/// Seeds are uint64 (ddc_experiment derives them with splitmix64, so half of them are above
/// 2^63) and ROS 2 parameters are int64: a seed is its two's-complement int64, so a tool can set
/// every seed ddc_experiment uses (ddc_stack_experiment does) and -1 means 2^64 − 1.
std::uint64_t declare_seed(Target store, std::string name, std::uint64_t default_value,
                           std::string description) {
  return static_cast<std::uint64_t>(declare_integer(store, std::move(name),
                                                    static_cast<std::int64_t>(default_value),
                                                    std::numeric_limits<std::int64_t>::min(),
                                                    std::numeric_limits<std::int64_t>::max(),
                                                    std::move(description) + " (uint64 as int64 bits)"));
}

/// Declares (if asked) and reads every controller parameter; the checks of combinations run
/// after every parameter is declared, so a bad combination never leaves some undeclared.
ControllerParams controller_params(Target store) {
  ControllerParams p;
  p.control_rate_hz = declare_double(store, "control_rate_hz", p.control_rate_hz, 0.1, 1000.0,
                                     "control ticks per second [Hz] (t_interval = 1/rate)");
  p.u_min_deg = declare_double(store, "u_min_deg", p.u_min_deg, -20.0, 55.0,
                               "ankle pitch command lower limit for every mode [deg]");
  p.u_max_deg = declare_double(store, "u_max_deg", p.u_max_deg, -20.0, 55.0,
                               "ankle pitch command upper limit for every mode [deg]");
  const double period_s = p.control_period_s();

  control::Pid1Params& pid1 = p.pid1;
  pid1.kp = declare_double(store, "pid1.kp", pid1.kp, 0.0, kNoUpperBound,
                           "PID1 proportional gain [deg per km/h]");
  pid1.ki = declare_double(store, "pid1.ki", pid1.ki, 0.0, kNoUpperBound,
                           "PID1 integral gain [deg per km/h s]");
  pid1.kd = declare_double(store, "pid1.kd", pid1.kd, 0.0, kNoUpperBound,
                           "PID1 derivative gain on -dv/dt [deg per km/h/s]");
  pid1.offset_deg = declare_double(store, "pid1.offset_deg", pid1.offset_deg, -20.0, 55.0,
                                   "PID1 output bias: the pedal contact angle [deg]");
  pid1.derivative_tau_s = declare_double(store, "pid1.derivative_tau_s", pid1.derivative_tau_s,
                                         0.0, 60.0, "PID1 low-pass of dv/dt [s]; 0 = unfiltered");
  pid1.slew_rate_dps = declare_double(store, "pid1.slew_rate_dps", pid1.slew_rate_dps, 0.0, kNoUpperBound,
                                      "PID1 command slew limit [deg/s]; 0 = off");
  pid1.u_min_deg = p.u_min_deg;
  pid1.u_max_deg = p.u_max_deg;
  pid1.nominal_period_s = period_s;

  control::Pid2Params& pid2 = p.pid2;
  pid2.kp = declare_double(store, "pid2.kp", pid2.kp, 0.0, kNoUpperBound,
                           "PID2 gain on the acceleration error [deg/s per km/h/s]");
  pid2.kd = declare_double(store, "pid2.kd", pid2.kd, 0.0, kNoUpperBound,
                           "PID2 gain on the acceleration error's change [deg per km/h/s]");
  pid2.t_delay_s = declare_double(store, "pid2.t_delay_s", pid2.t_delay_s, 1e-3, 600.0,
                                  "PID2 a_target = (v_target - v) / t_delay [s]");
  pid2.initial_deg = declare_double(store, "pid2.initial_deg", pid2.initial_deg, -20.0, 55.0,
                                    "PID2 command at reset: the pedal contact angle [deg]");
  pid2.u_min_deg = p.u_min_deg;
  pid2.u_max_deg = p.u_max_deg;
  pid2.nominal_period_s = period_s;

  control::RandomExplorerParams& random = p.random;
  random.step_min_deg = declare_double(store, "random.step_min_deg", random.step_min_deg, -50.0,
                                       50.0, "Random increment lower bound [deg]");
  random.step_max_deg = declare_double(store, "random.step_max_deg", random.step_max_deg, -50.0,
                                       50.0, "Random increment upper bound [deg]");
  random.initial_deg = declare_double(store, "random.initial_deg", random.initial_deg, -20.0, 55.0,
                                      "Random command before the first tick [deg]");
  random.seed = declare_seed(store, "random.seed", random.seed, "Random generator seed");
  random.u_min_deg = p.u_min_deg;
  random.u_max_deg = p.u_max_deg;

  ddcnet::OptimizerParams& ddc = p.ddc.optimizer;
  ddc.n_batch = declare_count(store, "ddc.n_batch", ddc.n_batch,
                              "stage 1: noisy copies of the warm start (N_batch)");
  ddc.delta_u_batch_deg = declare_double(store, "ddc.delta_u_batch_deg", ddc.delta_u_batch_deg,
                                         0.0, 90.0, "stage 1 noise half-width [deg]");
  ddc.n1 = declare_count(store, "ddc.n1", ddc.n1, "stage 1 updates per sequence (N_1)");
  ddc.beta1_deg = declare_double(store, "ddc.beta1_deg", ddc.beta1_deg, 0.0, 90.0,
                                 "stage 1 normalized step [deg]");
  ddc.n2 = declare_count(store, "ddc.n2", ddc.n2, "stage 2 updates of the best sequence (N_2)");
  ddc.beta2_deg = declare_double(store, "ddc.beta2_deg", ddc.beta2_deg, 0.0, 90.0,
                                 "stage 2 normalized step [deg]");
  ddc.alpha = declare_double(store, "ddc.alpha", ddc.alpha, 0.0, kNoUpperBound,
                             "weight of the command smoothness term (u in rad, v in km/h)");
  ddc.seed = declare_seed(store, "ddc.seed", ddc.seed, "optimizer noise seed");
  ddc.u_min_deg = p.u_min_deg;
  ddc.u_max_deg = p.u_max_deg;

  p.ddc.offset_correction =
      declare_bool(store, "ddc.offset_correction", p.ddc.offset_correction,
                   "beyond the paper: correct the model's bias estimated from its prediction error");
  ddcnet::OffsetParams& offset = p.ddc.offset;
  offset.time_constant_s = declare_double(store, "ddc.offset.time_constant_s",
                                          offset.time_constant_s, 1e-3, 3600.0,
                                          "low-pass of the prediction residual [s]");
  offset.max_offset_kmh = declare_double(store, "ddc.offset.max_offset_kmh", offset.max_offset_kmh,
                                         0.0, 60.0, "bound of the residual estimate [km/h]");
  offset.prediction_lag_ticks = static_cast<int>(
      declare_integer(store, "ddc.offset.prediction_lag_ticks", offset.prediction_lag_ticks, 1,
                      1000, "residual against the prediction made this many ticks earlier"));
  offset.ki_per_s = declare_double(store, "ddc.offset.ki_per_s", offset.ki_per_s, 0.0,
                                   kNoUpperBound, "integral on the tracking error [1/s]; 0 = off");
  offset.max_integral_kmh = declare_double(store, "ddc.offset.max_integral_kmh",
                                           offset.max_integral_kmh, 0.0, 60.0,
                                           "bound of the integral term [km/h]");
  offset.integrate_within_fraction = declare_double(
      store, "ddc.offset.integrate_within_fraction", offset.integrate_within_fraction, 0.0, 10.0,
      "integrate only while |target - v| <= this fraction of the target; 0 = always");
  offset.per_step = declare_bool(store, "ddc.offset.per_step", offset.per_step,
                                 "one offset per horizon step from the k-step residuals");
  p.ddc.reference_time_constant_s = declare_double(
      store, "ddc.reference_time_constant_s", p.ddc.reference_time_constant_s, 0.0, 60.0,
      "time constant of the reference trajectory from the measured speed to the target [s]; 0 = the paper's step");
  p.ddc.nominal_period_s = period_s;
  // Modes spc and deepc (issue 17): predictive_mode.cpp.
  p.predictive = predictive_mode_params(store.store, store.declaring, p.u_min_deg, p.u_max_deg, period_s);

  // Issue 12 (off by default): risk term and trust gate (trust_gate.hpp).
  ddc.risk_weight = declare_double(store, "ddc.risk_weight", ddc.risk_weight, 0.0, kNoUpperBound,
                                   "weight of the ensemble members' prediction variance in the loss; 0 = off");
  TrustParams& trust = p.ddc.trust;
  trust.enabled = declare_bool(store, "ddc.trust.enabled", trust.enabled,
                               "blend towards a PI through the model's steady-state inverse while the model is unsure");
  trust.close_above_kmh = declare_double(store, "ddc.trust.close_above_kmh", trust.close_above_kmh,
                                         1e-6, 100.0, "uncertainty above which the gate closes [km/h]");
  trust.open_below_kmh = declare_double(store, "ddc.trust.open_below_kmh", trust.open_below_kmh,
                                        1e-6, 100.0, "uncertainty below which it opens again [km/h]");
  trust.blend_time_s = declare_double(store, "ddc.trust.blend_time_s", trust.blend_time_s, 1e-3,
                                      60.0, "time of the blend from DDC to the fallback or back [s]");
  trust.spread_weight = declare_double(store, "ddc.trust.spread_weight", trust.spread_weight, 0.0,
                                       100.0, "weight of the ensemble spread in the uncertainty");
  trust.residual_weight = declare_double(store, "ddc.trust.residual_weight", trust.residual_weight,
                                         0.0, 100.0, "weight of the filtered k-step residual in the uncertainty");
  trust.residual_lag_ticks = static_cast<int>(
      declare_integer(store, "ddc.trust.residual_lag_ticks", trust.residual_lag_ticks, 1, 1000,
                      "k of the k-step residual (<= the model's horizon)"));
  trust.residual_time_constant_s =
      declare_double(store, "ddc.trust.residual_time_constant_s", trust.residual_time_constant_s,
                     1e-3, 3600.0, "low-pass of the |k-step residual| [s]");
  trust.fallback_kp = declare_double(store, "ddc.trust.fallback_kp", trust.fallback_kp, 0.0, 100.0,
                                     "fallback PI proportional gain, in km/h per km/h");
  trust.fallback_ki_per_s = declare_double(store, "ddc.trust.fallback_ki_per_s",
                                           trust.fallback_ki_per_s, 0.0, 100.0,
                                           "fallback PI integral gain [1/s]");
  trust.fallback_max_integral_kmh =
      declare_double(store, "ddc.trust.fallback_max_integral_kmh", trust.fallback_max_integral_kmh,
                     0.0, 60.0, "bound of the fallback integral [km/h]");

  // Issue 12 item 4 (off by default): fast online adaptation (ddc_controller.hpp AdaptParams).
  AdaptParams& adapt = p.ddc.adapt;
  adapt.enabled = declare_bool(store, "ddc.adapt.enabled", adapt.enabled,
                               "every period_s a few bounded gradient steps on the newest rows, used only if "
                               "they predict the held-out newest rows better");
  adapt.period_s = declare_double(store, "ddc.adapt.period_s", adapt.period_s, 0.05, 3600.0,
                                  "controller time between updates [s]");
  adapt.window_s = declare_double(store, "ddc.adapt.window_s", adapt.window_s, 0.2, 3600.0,
                                  "newest rows an update uses, training and held-out [s]");
  adapt.holdout_s = declare_double(store, "ddc.adapt.holdout_s", adapt.holdout_s, 0.2, 3600.0,
                                   "newest rows held out to validate an update [s] (< window_s)");
  adapt.min_known_steps = static_cast<int>(
      declare_integer(store, "ddc.adapt.min_known_steps", adapt.min_known_steps, 1, 1000,
                      "known target steps a window needs (<= the model's horizon)"));
  adapt.min_windows = static_cast<int>(declare_integer(store, "ddc.adapt.min_windows", adapt.min_windows, 1, 100000,
                                                       "training and held-out windows an update needs"));
  adapt.options.steps = static_cast<int>(declare_integer(store, "ddc.adapt.steps", adapt.options.steps, 1, 1000,
                                                         "gradient steps per update"));
  adapt.options.learning_rate = declare_double(store, "ddc.adapt.learning_rate", adapt.options.learning_rate,
                                               1e-9, 100.0, "gradient step size on the standardized MSE");
  adapt.options.max_step_norm = declare_double(store, "ddc.adapt.max_step_norm", adapt.options.max_step_norm,
                                               1e-9, 100.0, "bound of each step's parameter change (L2 norm per member)");
  adapt.options.margin = declare_double(store, "ddc.adapt.margin", adapt.options.margin, 0.0, 0.99,
                                        "relative held-out improvement an update needs to be used");
  if (adapt.enabled) adapt.validate();

  if (!(p.u_min_deg < p.u_max_deg)) {
    throw control::ControlError("u_min_deg = " + std::to_string(p.u_min_deg) +
                                ": must be < u_max_deg = " + std::to_string(p.u_max_deg));
  }
  pid1.validate();
  pid2.validate();
  random.validate();
  ddc.validate();
  offset.validate();
  p.predictive.spc.validate();
  p.predictive.deepc.validate();
  trust.validate();
  return p;
}

std::string declare_string(Target target, std::string name, std::string default_value,
                           std::string description, std::string constraints = {}) {
  if (target.declaring != nullptr) {
    core::ParameterDescriptor descriptor;
    descriptor.name = name;
    descriptor.type = core::ParameterType::String;
    descriptor.description = std::move(description);
    descriptor.additional_constraints = std::move(constraints);
    target.declaring->declare(std::move(descriptor), std::move(default_value));
  }
  return target.store.get_as<std::string>(name);
}

/// Declares (if asked) and reads the node-only parameters.
ControllerNodeParams node_params(Target store) {
  ControllerNodeParams p;
  p.mode = declare_string(store, "mode", p.mode,
                          "control mode; switchable at run time (ddc needs a model)",
                          std::string("one of ") + kModeNames);
  p.target_kmh = declare_double(store, "target_kmh", p.target_kmh, 0.0, 60.0,
                                "constant speed target [km/h]; a new value replaces the profile");
  p.target_max_kmh = declare_double(store, "target_max_kmh", p.target_max_kmh, 0.0, 60.0,
                                    "highest speed target accepted from any source [km/h]");
  p.model_file = declare_string(store, "model_file", p.model_file,
                                "DDC-Net model loaded at configure; empty = wait for trainer/model");
  p.joint_name = declare_string(store, "joint_name", p.joint_name,
                                "joint commanded in musashi/joint_command and read from joint_state");
  p.safety_rate_hz = declare_double(store, "safety_rate_hz", p.safety_rate_hz, 1.0, 1000.0,
                                    "staleness checks and release-ramp updates per second [Hz]");
  SafetyParams& safety = p.safety;
  safety.stale_timeout_s = declare_double(store, "stale_timeout_s", safety.stale_timeout_s, 0.01, 10.0,
                                          "no vehicle/state for longer than this is a fault [s]");
  safety.joint_state_timeout_s =
      declare_double(store, "joint_state_timeout_s", safety.joint_state_timeout_s, 0.01, 10.0,
                     "no musashi/joint_state for longer than this is a fault [s]");
  safety.release_rate_dps = declare_double(store, "release_rate_dps", safety.release_rate_dps, 1.0,
                                           10000.0, "release ramp speed towards u_min_deg [deg/s]");
  safety.arm_on_activate = declare_bool(store, "arm_on_activate", safety.arm_on_activate,
                                        "arm without an operator once data is fresh (simulations)");

  // Mode scheduled: the ranges of ddc_experiment's exploration.schedule.* (budget_s as its
  // exploration.duration_s, seed as random.seed).
  ScheduledModeParams& scheduled = p.scheduled;
  control::TargetScheduleParams& schedule = scheduled.schedule;
  schedule.levels_kmh = declare_doubles(store, "schedule.levels_kmh", schedule.levels_kmh, 0.0, 60.0,
                                        "mode scheduled: target levels [km/h], 0 = standstill");
  schedule.dwell_min_s = declare_double(store, "schedule.dwell_min_s", schedule.dwell_min_s, 0.2, 600.0,
                                        "mode scheduled: shortest dwell of a level [s]");
  schedule.dwell_max_s = declare_double(store, "schedule.dwell_max_s", schedule.dwell_max_s, 0.2, 600.0,
                                        "mode scheduled: longest dwell of a level [s]");
  schedule.dwell_per_kmh_s = declare_double(store, "schedule.dwell_per_kmh_s", schedule.dwell_per_kmh_s, 0.0,
                                            60.0, "mode scheduled: extra dwell per km/h of the level [s]");
  schedule.rest_s = declare_double(store, "schedule.rest_s", schedule.rest_s, 0.0, 600.0,
                                   "mode scheduled: target-0 segment after each non-zero level [s]");
  schedule.budget_s = declare_double(store, "schedule.budget_s", schedule.budget_s, 1.0, 3600.0,
                                     "mode scheduled: exploration length [s]; then the node goes idle");
  schedule.seed = declare_seed(store, "schedule.seed", schedule.seed,
                               "mode scheduled: seed of the level order and dwell times");
  scheduled.release_at_rest =
      declare_bool(store, "schedule.release_at_rest", scheduled.release_at_rest,
                   "mode scheduled: command back to random.initial_deg at each rest");
  scheduled.level_start_deg_per_kmh =
      declare_double(store, "schedule.level_start_deg_per_kmh", scheduled.level_start_deg_per_kmh, 0.0, 10.0,
                     "mode scheduled: command restart at a level, per km/h above random.initial_deg [deg]");

  // Mode active (issue 12 item 3): ddc_experiment's exploration.active.* (targets as its
  // run.targets_kmh; the whole budget is active, from the model already loaded).
  controller::ActiveAcquisitionParams& active = scheduled.active;
  active.enabled = true;
  active.targets_kmh = declare_doubles(store, "active.targets_kmh", active.targets_kmh, 0.1, 60.0,
                                       "mode active: the task's target speeds the candidates surround [km/h]");
  active.levels_per_target = static_cast<int>(declare_integer(store, "active.levels_per_target", active.levels_per_target, 1,
                                                          100, "mode active: candidate levels per target"));
  active.neighborhood = declare_double(store, "active.neighborhood", active.neighborhood, 0.0, 0.99,
                                       "mode active: candidates within +- this fraction of each target");
  active.dwell_s = declare_double(store, "active.dwell_s", active.dwell_s, 0.2, 600.0,
                                  "mode active: length of one dwell at a chosen level [s]");
  active.probes = static_cast<int>(declare_integer(store, "active.probes", active.probes, 1, 10000,
                                               "mode active: probe command sequences per candidate"));
  active.seed = declare_seed(store, "active.seed", active.seed, "mode active: seed of the probe sequences");
  scheduled.active_budget_s = declare_double(store, "active.budget_s", scheduled.active_budget_s, 0.2, 3600.0,
                                             "mode active: exploration length [s]; then the node goes idle");

  if (!parse_mode(p.mode)) {
    throw control::ControlError("mode = '" + p.mode + "': must be one of " + kModeNames);
  }
  if (p.joint_name.empty()) throw control::ControlError("joint_name = '': must name the joint");
  if (p.target_kmh > p.target_max_kmh) {
    throw control::ControlError("target_kmh = " + std::to_string(p.target_kmh) +
                                ": must be <= target_max_kmh = " + std::to_string(p.target_max_kmh));
  }
  safety.validate();
  schedule.validate();  // names "schedule.<field>", as the parameters
  active.validate("active");
  for (std::size_t i = 0; i < active.targets_kmh.size(); ++i) {
    if (active.targets_kmh[i] * (1.0 + active.neighborhood) > p.target_max_kmh) {
      throw control::ControlError("active.targets_kmh[" + std::to_string(i) + "] = " +
                                  std::to_string(active.targets_kmh[i]) + ": with active.neighborhood, must be <= "
                                  "target_max_kmh = " + std::to_string(p.target_max_kmh));
    }
  }
  for (std::size_t i = 0; i < schedule.levels_kmh.size(); ++i) {
    if (schedule.levels_kmh[i] > p.target_max_kmh) {
      throw control::ControlError("schedule.levels_kmh[" + std::to_string(i) + "] = " +
                                  std::to_string(schedule.levels_kmh[i]) + ": must be <= target_max_kmh = " +
                                  std::to_string(p.target_max_kmh));
    }
  }
  return p;
}

}  // namespace

control::ScheduledExplorerParams scheduled_explorer_params(const control::RandomExplorerParams& random,
                                                           const ScheduledModeParams& scheduled) {
  control::ScheduledExplorerParams p;
  p.random = random;
  p.schedule = scheduled.schedule;
  p.release_at_rest = scheduled.release_at_rest;
  p.level_start_deg_per_kmh = scheduled.level_start_deg_per_kmh;
  return p;
}

ControllerParams declare_controller_params(core::ParameterStore& store) {
  return controller_params(Target::declare(store));
}

void declare_controller_parameters(core::ParameterStore& store) {
  // Declaration only: the combination checks are controller_params_from()'s (at configure).
  try {
    controller_params(Target::declare(store));
  } catch (const control::ControlError&) {
  }
}

ControllerParams controller_params_from(const core::ParameterStore& store) {
  return controller_params(Target::read(store));
}

void declare_controller_node_parameters(core::ParameterStore& store) {
  try {
    node_params(Target::declare(store));
  } catch (const control::ControlError&) {
  }
}

ControllerNodeParams controller_node_params_from(const core::ParameterStore& store) {
  return node_params(Target::read(store));
}

ControllerParams load_controller_params(const std::string& path, const std::vector<std::string>& overlays) {
  core::ParameterStore store(kControllerNodeName);
  std::vector<core::ParameterOverride> overrides = core::load_parameter_file(path, kControllerNodeName);
  for (const std::string& overlay : overlays) {
    std::vector<core::ParameterOverride> more = core::load_parameter_file(overlay, kControllerNodeName);
    overrides.insert(overrides.end(), more.begin(), more.end());
  }
  store.set_overrides(std::move(overrides));
  ControllerParams params = declare_controller_params(store);
  // The node's own keys live in the same file; they are checked here too but not returned.
  node_params(Target::declare(store));
  const std::vector<core::ParameterOverride> unknown = store.unused_overrides();
  if (!unknown.empty()) {
    const core::ParameterOverride& first = unknown.front();
    throw core::ParameterError(first.source + ": " + first.parameter.name +
                               ": unknown controller parameter");
  }
  return params;
}

}  // namespace ddc::controller
