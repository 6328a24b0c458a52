#pragma once
/// @file
/// `ddc_experiment family` (issue 7): the protocol over a family of plants and seeds, for
/// every controller configuration a user would compare:
///
/// - pid1_nominal, pid2_nominal — the gains of controller.yaml (tuned on the nominal plant),
///   applied unchanged;
/// - pid1_retuned, pid2_retuned — tune-pid run on this plant (its robot time reported);
/// - ddc_<name> — DDC-Net trained on this plant's own exploration, for each DDC configuration
///   of the family file (`paper` = experiment.yaml + controller.yaml, the faithful method).
///
/// Each seed is a whole run_experiment() (its own exploration, training and plant noise), so
/// the seeds measure how reliably a method acquires a controller, not only noise.

#include <optional>
#include <string>
#include <vector>

#include "ddc/experiment/protocol.hpp"
#include "ddc/experiment/results.hpp"

namespace ddc::experiment {

/// A DDC configuration: the protocol file (exploration, training) and the controller file
/// (optimizer, offset correction) it uses.
struct DdcConfig {
  std::string name;             ///< row label suffix: "paper" → config "ddc_paper"
  std::string experiment_path;  ///< experiment.yaml-format file
  std::string controller_path;  ///< controller.yaml-format file
  std::vector<std::string> overlays;  ///< parameter files over both (ddc_experiment, controller entries)
};

/// What `family` runs, from a family file (config/family.yaml).
struct FamilySpec {
  std::vector<std::pair<std::string, std::string>> plants;  ///< (name, plant file), in order
  std::vector<std::uint64_t> seeds;
  std::vector<DdcConfig> ddc_configs;
  std::string table_path;       ///< joint-to-muscle table
  std::string controller_path;  ///< controller.yaml: the nominal PID gains
  std::string experiment_path;  ///< experiment.yaml: protocol of the PID runs and of tune-pid
};

/// Reads a family file; relative paths are relative to its directory.
/// @throws std::runtime_error naming the file and the bad entry.
FamilySpec load_family_spec(const std::string& path);

/// One run of the family: a plant, a configuration, a seed, a target.
struct FamilyRow {
  std::string plant;
  std::string config;  ///< "pid1_nominal", "pid1_retuned", "ddc_paper", …
  std::uint64_t seed = 0;
  RunMetrics metrics;
};

/// The tune-pid result of one plant.
struct FamilyTuning {
  std::string plant;
  control::Pid1Params pid1;
  control::Pid2Params pid2;
  double robot_time_s = 0;  ///< both searches, runs × run length
};

struct FamilyResult {
  std::vector<double> band_fractions;
  std::vector<FamilyRow> rows;
  std::vector<FamilyTuning> tunings;
};

/// Runs the family; writes results.json (rows with plant, config, seed), results.csv,
/// family_table.md (median and worst over the seeds) and tuned_gains_<plant>.yaml into
/// @p out_dir. @throws on any failure.
FamilyResult run_family(const FamilySpec& spec, const std::string& out_dir,
                        const Progress& progress = {});

/// `{"runs": [{"plant": …, "config": …, "seed": …, "controller": …, "target_kmh": …,
/// "t_conv_20_s": …|null, …}]}`.
std::string family_json(const FamilyResult& result);

/// Markdown table: per plant and configuration, T_conv per target and band as "median /
/// worst" over the seeds ("never" when a seed never converged), worst overshoot, and for
/// retuned PIDs the robot time of the search.
std::string family_table(const FamilyResult& result, const std::vector<double>& targets_kmh);

}  // namespace ddc::experiment
