#pragma once
/// @file
/// The paper's protocol (DESIGN §5) on the live stack, driven only through the nodes' topics,
/// parameters and services: record on, explore, record off, train, then every controller at
/// every target from rest (plant_sim/reset: a fresh plant, the same noise seed as the in-process
/// experiment's run) — for the paper's DDC configuration and for config/ddc_best.yaml, each with
/// its own exploration and training. Every seed is the in-process experiment's for the same
/// master seed, so each row can stand beside ddc_experiment's figure for that seed.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ddc/experiment/results.hpp"

namespace ddc::stack_experiment {

struct StackProtocolOptions {
  std::string out_dir = "out/stack_experiment";
  std::string experiment_path;   ///< config/experiment.yaml: durations, targets, bands, seeds
  std::string controller_path;   ///< config/controller.yaml: the controller's base parameters
  std::string paper_path;        ///< config/ddc_paper.yaml: the paper's DDC overlay
  std::string best_path;         ///< config/ddc_best.yaml: the best DDC overlay
  std::string plant_path;        ///< config/plant.yaml (only for the in-process reference)
  std::string table_path;        ///< config/joint_muscle_table.yaml (in-process reference)
  std::optional<std::uint64_t> seed;        ///< master seed (default: experiment.yaml's)
  std::optional<double> exploration_s;      ///< exploration length [s of sim time]
  std::optional<double> run_s;              ///< each evaluation run [s of sim time]
  std::vector<double> targets_kmh;          ///< empty = experiment.yaml's
  /// Rows to run, in this order within a target: pid1, pid2, ddc (the paper's DDC), ddc_best.
  std::vector<std::string> controllers = {"pid1", "pid2", "ddc", "ddc_best"};
  bool in_process = true;                   ///< also run ddc_experiment's protocol in-process
  bool plots = true;
  std::chrono::seconds timeout{60};         ///< wall-time bound of each wait and request
  std::string plant_sim = "plant_sim";
  std::string controller = "controller";
  std::string recorder = "dataset_recorder";
  std::string trainer = "trainer";
  std::vector<std::string> nodes = {"plant_sim", "vehicle_can_adapter", "muscle_actuator_adapter",
                                    "dataset_recorder", "trainer", "controller"};
};

/// One row: the stack's metrics and, when run, the in-process experiment's for the same seed.
struct StackRow {
  experiment::RunMetrics stack;
  std::optional<experiment::RunMetrics> in_process;
  double mean_solve_time_us = 0;  ///< the controller's reported solve time over the run
  /// What went wrong on the stack during the run, "" when nothing did: the controller's faults
  /// (it released the pedal: the row does not measure the method) or ticks that never came
  /// (the stack did not keep up with the real-time factor).
  std::string stack_problem;
  double achieved_real_time_factor = 0;  ///< plant_sim's, at the end of the run
};

struct StackResult {
  experiment::ResultsTable table;  ///< the stack's rows: results.json has ddc_experiment's schema
  std::vector<StackRow> rows;
  double wall_s = 0;               ///< wall time of the whole protocol
  /// Rows with a stack_problem: their figures are the stack's failure, not the method's.
  std::size_t problems() const;
};

using Progress = std::function<void(const std::string& line)>;

/// Runs the protocol against the stack on $ROS_DOMAIN_ID; writes results.json, results.csv,
/// comparison.md, <run>_frames.csv and plots/ into options.out_dir (created).
/// @throws StackError (a node refused or vanished, the clock stalled) or the loaders' errors.
StackResult run_stack_experiment(const StackProtocolOptions& options, const Progress& progress);

/// The table printed at the end: each row's T_conv per band and overshoot on the stack, the
/// in-process figure beside it, and their difference.
std::string format_comparison(const StackResult& result);

}  // namespace ddc::stack_experiment
