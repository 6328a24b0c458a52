#pragma once
/// @file
/// The whole simulated experiment of DESIGN §5 in one process, deterministic for a seed:
/// Random exploration → stream CSV → DDC-Net training → PID1, PID2 and DDC at every target,
/// each from rest on a fresh plant → metrics table.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/control/controller.hpp"
#include "ddc/controller/controller_params.hpp"
#include "ddc/ddcnet/train.hpp"
#include "ddc/experiment/episode.hpp"
#include "ddc/experiment/experiment_config.hpp"
#include "ddc/experiment/results.hpp"
#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"
#include "ddc/plant/params.hpp"

namespace ddc::experiment {

/// Everything the experiment reads, loaded and validated.
struct ExperimentSetup {
  plant::PlantParams plant;
  controller::ControllerParams controller;
  ExperimentConfig experiment;
  muscle::JointMuscleTable table;

  /// The adapter's command law: the table minus the plant's pretension (muscles.pretension).
  muscle::MuscleCommandMapper mapper() const;
};

/// One line of progress (no trailing newline); the CLI prints it on stderr.
using Progress = std::function<void(const std::string& line)>;

/// The seeds every random part of the experiment uses, all derived from the master seed
/// (splitmix64 of master and a fixed stream number), so one --seed reproduces everything and
/// no two parts share a random sequence.
struct Seeds {
  explicit Seeds(std::uint64_t master) : master_(master) {}
  std::uint64_t exploration_plant() const;  ///< plant noise during exploration
  std::uint64_t explorer() const;           ///< the Random rule's increments
  std::uint64_t training() const;           ///< DDC-Net initialization and batching
  std::uint64_t optimizer() const;          ///< DDC optimizer noise
  std::uint64_t schedule() const;           ///< scheduled exploration: level order and dwells
  std::uint64_t acquisition() const;        ///< active exploration: the probe sequences
  /// Plant noise of the evaluation runs at target @p index — the same for every controller,
  /// so they face the same disturbance.
  std::uint64_t evaluation_plant(std::size_t index) const;
  /// Plant noise of tune-pid's runs at target @p index, realisation @p realisation (0 keeps
  /// the single-realisation seeds of earlier versions): not the evaluation's, so gains are not
  /// tuned to the very noise they are judged on.
  std::uint64_t tuning_plant(std::size_t index, std::size_t realisation = 0) const;

 private:
  std::uint64_t derive(std::uint64_t stream) const;
  std::uint64_t master_;
};

/// One evaluation run.
struct RunRecord {
  std::string name;  ///< file stem: "pid1_5kmh"
  RunMetrics metrics;
  Episode episode;
};

struct ExperimentResult {
  Episode exploration;
  ddcnet::TrainResult training;
  std::vector<RunRecord> runs;  ///< per target, per controller (pid1, pid2, ddc)
  ResultsTable table;
};

/// Metrics of @p episode against its constant @p target_kmh on the 50 Hz speed frames; rms
/// is taken after T_conv of the widest band.
/// Writes @p episode's 50 Hz samples (time_s, speed_kmh, joint_encoder_deg, command_deg) to
/// @p path atomically: the <run>_frames.csv behind the metrics and plots.
/// @throws OutputError when it cannot be written.
void write_frames(const std::string& path, const Episode& episode);

RunMetrics compute_metrics(const Episode& episode, std::string controller, double target_kmh,
                           const std::vector<double>& bands);

/// "pid1_5kmh", "ddc_7.5kmh".
std::string run_name(std::string_view controller, double target_kmh);

/// A fresh plant for one run, as the protocol makes them.
plant::Plant make_plant(const ExperimentSetup& setup, std::uint64_t seed);

/// The run spec of the protocol: duration, control period, target and plant step.
EpisodeSpec make_spec(const ExperimentSetup& setup, double duration_s, double target_kmh);

/// Runs the protocol and writes into @p out_dir (which must exist): exploration.csv and one
/// stream CSV per run (<run_name>.csv); exploration_frames.csv and <run_name>_frames.csv (the
/// 50 Hz samples the metrics and plots use); ddc_<target>kmh_solutions.csv (per tick: DDC's
/// predicted s_{t+1} and s_{t+N}, offset, loss); model.ddcnet; results.json and results.csv
/// (atomically). Training reads exploration.csv back, as the offline trainer would.
/// @throws on any failure.
ExperimentResult run_experiment(const ExperimentSetup& setup, const std::string& out_dir,
                                const Progress& progress = {});

}  // namespace ddc::experiment
