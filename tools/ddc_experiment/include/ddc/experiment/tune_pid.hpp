#pragma once
/// @file
/// tune-pid: an honest gain search for PID1 and PID2 on a given plant — the same search, with
/// the same budget, for both — and the robot time it would cost on the real car.

#include <optional>
#include <string>
#include <vector>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/experiment/episode.hpp"
#include "ddc/experiment/protocol.hpp"

namespace ddc::experiment {

/// Number of sign changes of v − target in the last rule.window_s of the run, counting a
/// change only when the error passes through the whole band ±max(hysteresis · target,
/// noise_sigmas · speed_noise_kmh) (so sensor noise inside the band does not count).
int error_sign_changes(const Episode& episode, double target_kmh, const OscillationRule& rule,
                       double speed_noise_kmh = 0.0);

/// One tunable gain: searched log-spaced over [min, max], with 0 as an extra grid value when
/// include_zero (e.g. a derivative gain that may be best off).
struct GainAxis {
  std::string name;  ///< parameter name, "pid1.kp"
  double min = 0;
  double max = 0;
  bool include_zero = false;
};

/// How one gain set did: at every target, from rest on a fresh plant, on each of the
/// experiment's tune_noise_realisations plant-noise realisations.
struct Evaluation {
  std::vector<double> gains;                   ///< in GainAxis order
  /// [target][band], flattened target-major: the worst over the realisations (never if any
  /// realisation never converged).
  std::vector<std::optional<double>> t_conv_s;
  bool oscillating = false;                    ///< sustained oscillation in some run
  /// Mean over the realisations of Σ T_conv over targets × bands (never = 2 × run length);
  /// +inf if oscillating.
  double cost = 0;
};

/// One controller's search.
struct TuneOutcome {
  std::string controller;        ///< "pid1", "pid2"
  std::vector<GainAxis> axes;
  Evaluation best;
  int candidates = 0;            ///< gain sets evaluated
  int rejected_oscillating = 0;  ///< of those, rejected for sustained oscillation
  int runs = 0;                  ///< closed-loop runs (candidates × targets × realisations)
  double robot_time_s = 0;       ///< runs × run length: what the search costs on the robot
};

struct TuneReport {
  control::Pid1Params pid1;  ///< the setup's PID1 params with the best gains
  control::Pid2Params pid2;
  TuneOutcome pid1_outcome;
  TuneOutcome pid2_outcome;
};

/// The axes searched for each controller.
std::vector<GainAxis> pid1_axes();
std::vector<GainAxis> pid2_axes();

/// Grid search (experiment.tune_grid_points per axis, log-spaced) followed by
/// experiment.tune_refine_rounds rounds of coordinate search with halving log steps, for
/// PID1 (kp, ki, kd) and PID2 (kp, kd, t_delay_s) alike. Runs use Seeds::tuning_plant noise,
/// not the evaluation's. Deterministic: the same report for every @p jobs (the independent gain
/// sets of the grid and of each refinement step run on that many threads). One progress line
/// per finished grid or refinement round, with runs done / planned and an ETA.
TuneReport tune_pid(const ExperimentSetup& setup, const Progress& progress = {}, int jobs = 1);

/// Closed-loop runs tune_pid makes at most with @p config (grid + every refinement try, both
/// controllers); fewer when refinement revisits a gain set.
std::size_t planned_tune_runs(const ExperimentConfig& config);

/// The tuned gains as a controller.yaml fragment (pid1.*, pid2.* under ros__parameters).
std::string tuned_gains_yaml(const TuneReport& report);

}  // namespace ddc::experiment
