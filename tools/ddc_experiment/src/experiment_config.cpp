#include "ddc/experiment/experiment_config.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "ddc/core/parameter_file.hpp"

namespace ddc::experiment {
namespace {

core::ParameterDescriptor describe(std::string name, core::ParameterType type,
                                   std::string description) {
  core::ParameterDescriptor d;
  d.name = std::move(name);
  d.type = type;
  d.description = std::move(description);
  d.read_only = true;
  return d;
}

double real(core::ParameterStore& store, std::string name, double value, double from, double to,
            std::string description) {
  core::ParameterDescriptor d = describe(name, core::ParameterType::Double, std::move(description));
  d.floating_point_range = core::FloatingPointRange{from, to, 0.0};
  store.declare(std::move(d), value);
  return store.get_as<double>(name);
}

std::int64_t integer(core::ParameterStore& store, std::string name, std::int64_t value,
                     std::int64_t from, std::int64_t to, std::string description) {
  core::ParameterDescriptor d = describe(name, core::ParameterType::Integer, std::move(description));
  d.integer_range = core::IntegerRange{from, to, 0};
  store.declare(std::move(d), value);
  return store.get_as<std::int64_t>(name);
}

std::vector<double> reals(core::ParameterStore& store, std::string name, std::vector<double> value,
                          double from, double to, std::string description) {
  core::ParameterDescriptor d =
      describe(name, core::ParameterType::DoubleArray, std::move(description));
  d.floating_point_range = core::FloatingPointRange{from, to, 0.0};
  store.declare(std::move(d), std::move(value));
  std::vector<double> result = store.get_as<std::vector<double>>(name);
  if (result.empty()) throw core::ParameterError(name + " = []: must not be empty");
  return result;
}

std::vector<int> integers(core::ParameterStore& store, std::string name, std::vector<int> value,
                          std::int64_t from, std::int64_t to, std::string description) {
  core::ParameterDescriptor d =
      describe(name, core::ParameterType::IntegerArray, std::move(description));
  d.integer_range = core::IntegerRange{from, to, 0};
  store.declare(std::move(d), std::vector<std::int64_t>(value.begin(), value.end()));
  const auto result = std::get<std::vector<std::int64_t>>(store.get(name));
  if (result.empty()) throw core::ParameterError(name + " = []: must not be empty");
  return std::vector<int>(result.begin(), result.end());
}

}  // namespace

ExperimentConfig declare_experiment_config(core::ParameterStore& store) {
  ExperimentConfig c;
  c.seed = static_cast<std::uint64_t>(
      integer(store, "seed", static_cast<std::int64_t>(c.seed), 0,
              std::numeric_limits<std::int64_t>::max(), "master seed of the whole experiment"));
  c.exploration_duration_s = real(store, "exploration.duration_s", c.exploration_duration_s, 1.0,
                                  3600.0, "Random exploration length [s]");
  c.exploration_target_kmh = real(store, "exploration.target_kmh", c.exploration_target_kmh, 0.0,
                                  60.0, "v_target of the Random exploration rule [km/h]");
  {
    core::ParameterDescriptor d = describe("exploration.mode", core::ParameterType::String,
                                           "random (the paper) or scheduled (beyond the paper)");
    d.additional_constraints = "one of random, scheduled";
    store.declare(std::move(d), c.exploration_mode);
    c.exploration_mode = store.get_as<std::string>("exploration.mode");
    if (c.exploration_mode != "random" && c.exploration_mode != "scheduled") {
      throw core::ParameterError("exploration.mode = '" + c.exploration_mode +
                                 "': must be random or scheduled");
    }
  }
  control::TargetScheduleParams& schedule = c.exploration_schedule;
  schedule.levels_kmh = reals(store, "exploration.schedule.levels_kmh", schedule.levels_kmh, 0.0,
                              60.0, "scheduled exploration: target levels [km/h], 0 = standstill");
  schedule.dwell_min_s = real(store, "exploration.schedule.dwell_min_s", schedule.dwell_min_s, 0.2,
                              600.0, "scheduled exploration: shortest dwell of a level [s]");
  schedule.dwell_max_s = real(store, "exploration.schedule.dwell_max_s", schedule.dwell_max_s, 0.2,
                              600.0, "scheduled exploration: longest dwell of a level [s]");
  schedule.dwell_per_kmh_s =
      real(store, "exploration.schedule.dwell_per_kmh_s", schedule.dwell_per_kmh_s, 0.0, 60.0,
           "scheduled exploration: extra dwell per km/h of the level [s]");
  schedule.rest_s = real(store, "exploration.schedule.rest_s", schedule.rest_s, 0.0, 600.0,
                         "scheduled exploration: target-0 segment after each level [s]");
  {
    core::ParameterDescriptor d =
        describe("exploration.schedule.release_at_rest", core::ParameterType::Bool,
                 "scheduled exploration: command back to random.initial_deg at each rest");
    store.declare(std::move(d), c.exploration_release_at_rest);
    c.exploration_release_at_rest = store.get_as<bool>("exploration.schedule.release_at_rest");
  }
  c.exploration_level_start_deg_per_kmh =
      real(store, "exploration.schedule.level_start_deg_per_kmh",
           c.exploration_level_start_deg_per_kmh, 0.0, 10.0,
           "scheduled exploration: command restart at a level, per km/h above initial [deg]");
  {
    controller::ActiveAcquisitionParams& a = c.exploration_active;
    core::ParameterDescriptor d = describe("exploration.active.enabled", core::ParameterType::Bool,
                                           "beyond the paper (issue 12): the budget's last part where the ensemble disagrees");
    store.declare(std::move(d), a.enabled);
    a.enabled = store.get_as<bool>("exploration.active.enabled");
    a.fraction = real(store, "exploration.active.fraction", a.fraction, 0.01, 0.99,
                      "active exploration: share of the budget, at its end");
    a.levels_per_target = static_cast<int>(integer(store, "exploration.active.levels_per_target", a.levels_per_target,
                                                   1, 100, "active exploration: candidate levels per run target"));
    a.neighborhood = real(store, "exploration.active.neighborhood", a.neighborhood, 0.0, 0.99,
                          "active exploration: candidates within +- this fraction of each target");
    a.dwell_s = real(store, "exploration.active.dwell_s", a.dwell_s, 0.2, 600.0,
                     "active exploration: length of one dwell at a chosen level [s]");
    a.probes = static_cast<int>(integer(store, "exploration.active.probes", a.probes, 1, 10000,
                                        "active exploration: probe command sequences per candidate"));
  }
  c.run_duration_s = real(store, "run.duration_s", c.run_duration_s, 1.0, 3600.0,
                          "length of each evaluation run [s]");
  c.targets_kmh = reals(store, "run.targets_kmh", c.targets_kmh, 0.1, 60.0,
                        "evaluation speed targets [km/h]");
  c.bands = reals(store, "run.bands", c.bands, 0.001, 1.0,
                  "T_conv bands as fractions of the target (0.2 = 20 %)");
  c.training_epochs = static_cast<int>(
      integer(store, "training.epochs", c.training_epochs, 1, 100000, "DDC-Net training epochs"));
  c.progress_every_epochs =
      static_cast<int>(integer(store, "training.progress_every_epochs", c.progress_every_epochs, 1,
                               100000, "one progress line per this many epochs"));
  c.horizon = static_cast<int>(
      integer(store, "training.horizon", c.horizon, 1, 1000, "N: horizon of DDC-Net [ticks]"));
  c.hidden = integers(store, "training.hidden", c.hidden, 1, 10000, "DDC-Net hidden layer widths");
  c.past_commands = static_cast<int>(integer(store, "training.past_commands", c.past_commands, 0,
                                             100, "beyond the paper: K past commands in i_t"));
  c.past_speeds = static_cast<int>(integer(store, "training.past_speeds", c.past_speeds, 0, 100,
                                           "beyond the paper: M past speeds in i_t"));
  {
    core::ParameterDescriptor d = describe("training.delta_output", core::ParameterType::Bool,
                                           "beyond the paper: predict speed changes from v_t");
    store.declare(std::move(d), c.delta_output);
    c.delta_output = store.get_as<bool>("training.delta_output");
  }
  c.ensemble_members = static_cast<int>(integer(store, "training.ensemble_members", c.ensemble_members, 1, 16,
                                                "beyond the paper: networks averaged by DDC (1 = one network)"));
  {
    core::ParameterDescriptor d = describe("training.arx", core::ParameterType::Bool,
                                           "beyond the paper (issue 12): ARX part + networks on its residual");
    store.declare(std::move(d), c.arx);
    c.arx = store.get_as<bool>("training.arx");
  }
  c.arx_ridge = real(store, "training.arx_ridge", c.arx_ridge, 0.0, 1e6,
                     "ridge weight of the ARX fit on standardized inputs");
  {
    RefitConfig& r = c.refit;
    core::ParameterDescriptor d = describe("refit.enabled", core::ParameterType::Bool,
                                           "beyond the paper: closed-loop refit during DDC runs");
    store.declare(std::move(d), r.enabled);
    r.enabled = store.get_as<bool>("refit.enabled");
    r.period_s = real(store, "refit.period_s", r.period_s, 0.2, 3600.0,
                      "run time between closed-loop refits [s]");
    r.window_s = real(store, "refit.window_s", r.window_s, 1.0, 3600.0,
                      "newest closed-loop rows a refit uses [s]");
    r.epochs = static_cast<int>(
        integer(store, "refit.epochs", r.epochs, 1, 100000, "refit candidate training epochs"));
    r.holdout_fraction = real(store, "refit.holdout_fraction", r.holdout_fraction, 0.01, 0.99,
                              "newest fraction of the recent rows held out to compare models");
    r.margin = real(store, "refit.margin", r.margin, 0.0, 0.99,
                    "relative holdout-loss improvement a refit needs to be used");
    r.min_windows = static_cast<int>(integer(store, "refit.min_windows", r.min_windows, 1, 100000,
                                             "holdout and training windows a refit needs"));
  }
  c.oscillation.window_s = real(store, "tune.oscillation_window_s", c.oscillation.window_s, 0.2,
                                3600.0, "tail of a run checked for sustained oscillation [s]");
  c.oscillation.hysteresis_fraction =
      real(store, "tune.oscillation_hysteresis", c.oscillation.hysteresis_fraction, 0.0, 1.0,
           "error sign changes count only through +-this fraction of the target");
  c.oscillation.max_crossings =
      static_cast<int>(integer(store, "tune.oscillation_max_crossings", c.oscillation.max_crossings,
                               1, 100000, "this many sign changes in the window = oscillating"));
  c.oscillation.noise_sigmas =
      real(store, "tune.oscillation_noise_sigmas", c.oscillation.noise_sigmas, 0.0, 100.0,
           "the band is at least this many speed-noise rms wide");
  c.tune_grid_points = static_cast<int>(
      integer(store, "tune.grid_points", c.tune_grid_points, 2, 50, "grid points per gain"));
  c.tune_refine_rounds = static_cast<int>(integer(store, "tune.refine_rounds", c.tune_refine_rounds,
                                                  0, 100, "coordinate-search rounds"));
  c.tune_noise_realisations = static_cast<int>(
      integer(store, "tune.noise_realisations", c.tune_noise_realisations, 1, 100,
              "plant-noise realisations each gain set is scored on (mean cost)"));
  c.exploration_active.targets_kmh = c.targets_kmh;
  if (c.exploration_active.enabled) {
    if (c.exploration_mode != "scheduled") {
      throw core::ParameterError("exploration.active.enabled with exploration.mode = '" + c.exploration_mode +
                                 "': the active part follows the scheduled exploration (mode scheduled)");
    }
    if (c.ensemble_members < 2) {
      throw core::ParameterError("exploration.active.enabled with training.ensemble_members = " +
                                 std::to_string(c.ensemble_members) +
                                 ": the active part needs the spread of an ensemble of at least 2");
    }
    if (c.refit.enabled) {
      throw core::ParameterError("exploration.active.enabled with refit.enabled: not supported together");
    }
  }
  if (c.run_duration_s <= c.oscillation.window_s) {
    throw core::ParameterError("tune.oscillation_window_s = " +
                               std::to_string(c.oscillation.window_s) +
                               ": must be shorter than run.duration_s");
  }
  return c;
}

ExperimentConfig load_experiment_config(const std::string& path,
                                        const std::vector<std::string>& overlays) {
  core::ParameterStore store(kExperimentNodeName);
  std::vector<core::ParameterOverride> overrides = core::load_parameter_file(path, kExperimentNodeName);
  for (const std::string& overlay : overlays) {
    std::vector<core::ParameterOverride> more = core::load_parameter_file(overlay, kExperimentNodeName);
    overrides.insert(overrides.end(), more.begin(), more.end());
  }
  store.set_overrides(std::move(overrides));
  ExperimentConfig config = declare_experiment_config(store);
  const std::vector<core::ParameterOverride> unknown = store.unused_overrides();
  if (!unknown.empty()) {
    throw core::ParameterError(unknown.front().source + ": " + unknown.front().parameter.name +
                               ": unknown experiment parameter");
  }
  return config;
}

}  // namespace ddc::experiment
