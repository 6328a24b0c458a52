#pragma once
/// @file
/// The protocol of the simulated experiment (DESIGN §5), read from config/experiment.yaml.

#include <cstdint>
#include <string>
#include <vector>

#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/core/parameters.hpp"

namespace ddc::experiment {

/// Node name of the experiment in parameter files.
inline constexpr const char* kExperimentNodeName = "ddc_experiment";

/// When a PID run counts as oscillating (tune-pid rejects such gains): in the last window_s of
/// the run the speed error v − target changes sign, through a hysteresis band of
/// ±max(hysteresis_fraction · target, noise_sigmas · the plant's speed-sensor noise rms), at
/// least max_crossings times. The noise term keeps a noisy sensor's own excursions from
/// counting as a limit cycle (with ±2 % alone, the noisy plant rejected every fast gain set).
struct OscillationRule {
  double window_s = 10.0;
  double hysteresis_fraction = 0.02;
  int max_crossings = 4;
  double noise_sigmas = 3.0;
};

/// Closed-loop refit during each DDC evaluation run (beyond the paper, issue 7 item 4; see
/// ddcnet/refit.hpp): every period_s of run time the model is retrained on the exploration
/// stream plus the run's rows so far, and swapped in between ticks when it predicts the run's
/// newest rows better. Off by default: the paper's method and its results stay unchanged.
struct RefitConfig {
  bool enabled = false;
  double period_s = 2.0;           ///< run time between refits [s]
  double window_s = 40.0;          ///< recent closed-loop rows used [s] (≥ run length = all of it)
  int epochs = 100;                ///< candidate training epochs
  double holdout_fraction = 0.5;   ///< newest fraction of the recent rows held out to compare
  double margin = 0.05;            ///< relative improvement the candidate needs on the holdout
  int min_windows = 5;             ///< holdout and recent training windows needed to refit
};

struct ExperimentConfig {
  std::uint64_t seed = 1;                        ///< master seed; every other seed derives from it
  double exploration_duration_s = 60.0;          ///< Random exploration length [s] (300 samples at 5 Hz)
  double exploration_target_kmh = 7.5;           ///< v_target of the Random rule [km/h] (mode "random")
  /// Beyond the paper: "random" = the paper's rule around exploration_target_kmh; "scheduled"
  /// = the same rule driven by a target schedule that visits standstill, low and high speeds
  /// and starts episodes from rest (control::ScheduledExplorer), within the same budget.
  std::string exploration_mode = "random";
  /// The schedule of mode "scheduled" (budget_s = exploration_duration_s; seed and the Random
  /// rule's params are filled in by the protocol). release_at_rest and level_start below.
  control::TargetScheduleParams exploration_schedule;
  bool exploration_release_at_rest = true;       ///< see ScheduledExplorerParams
  double exploration_level_start_deg_per_kmh = 1.5;  ///< see ScheduledExplorerParams
  /// Issue 12 item 3 (off): the scheduled exploration's last `fraction` of the budget goes to
  /// the levels near run.targets_kmh where an ensemble fitted on the first part disagrees most
  /// (controller::ActiveExplorer; targets_kmh is filled from run.targets_kmh). Needs mode
  /// scheduled and training.ensemble_members >= 2.
  controller::ActiveAcquisitionParams exploration_active;
  double run_duration_s = 40.0;                  ///< each evaluation run [s]
  std::vector<double> targets_kmh = {5.0, 10.0}; ///< evaluation targets [km/h]
  std::vector<double> bands = {0.2, 0.1};        ///< T_conv bands, fractions of the target
  /// Controllers run at every target, in this order (`--controllers`; not a file key): pid1,
  /// pid2, ddc (the paper's table), spc, deepc (issue 17).
  std::vector<std::string> controllers = {"pid1", "pid2", "ddc"};
  int training_epochs = 100;                     ///< DDC-Net epochs (DESIGN §5)
  int progress_every_epochs = 10;                ///< one progress line per this many epochs
  int horizon = 30;                              ///< N: commands and predicted speeds per window
  std::vector<int> hidden = {80, 50, 20};        ///< DDC-Net hidden layer widths
  // Beyond the paper (DESIGN §5), off by default so the faithful method stays measurable:
  int past_commands = 0;                         ///< K commands sent before tick t in i_t
  int past_speeds = 0;                           ///< M speeds measured before tick t in i_t
  bool delta_output = false;                     ///< network predicts s_{t+k} − v_t
  /// Networks trained with seeds training, training + 1, …; DDC uses their mean prediction
  /// (PETS-style ensemble). 1 = the paper's single network.
  int ensemble_members = 1;
  /// Issue 12: a structured model, a ridge ARX predictor of the horizon fitted in closed form
  /// and the network(s) trained on its residual (ddcnet/arx.hpp). false = the network alone.
  bool arx = false;
  double arx_ridge = 1e-3;                       ///< λ of the ARX fit (standardized inputs)
  RefitConfig refit;                             ///< closed-loop refit (off)
  OscillationRule oscillation;                   ///< tune-pid's rejection rule
  int tune_grid_points = 5;                      ///< tune-pid: grid points per gain (log-spaced)
  int tune_refine_rounds = 4;                    ///< tune-pid: coordinate-search rounds after the grid
  /// tune-pid: plant-noise realisations every gain set is run on (per target); its cost is
  /// the mean over them, and it is rejected if any of them oscillates. 1 = one realisation.
  int tune_noise_realisations = 3;

  /// Seconds of run counted for a T_conv that never happened (tune-pid's cost).
  double never_converged_cost_s() const { return 2.0 * run_duration_s; }
};

/// Declares every key on @p store (types, ranges, descriptions) and returns the values.
ExperimentConfig declare_experiment_config(core::ParameterStore& store);

/// Reads the `ddc_experiment` entries of a ROS 2-format parameter file, then those of each
/// overlay in order (a later value wins; e.g. config/ddc_best.yaml).
/// @throws core::ParameterFileError / core::ParameterError naming the key, value and file:line
///         (also for unknown keys).
ExperimentConfig load_experiment_config(const std::string& path,
                                        const std::vector<std::string>& overlays = {});

}  // namespace ddc::experiment
