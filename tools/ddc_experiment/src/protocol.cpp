#include "ddc/experiment/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "ddc/control/metrics.hpp"
#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/control/coverage.hpp"
#include "ddc/control/random_explorer.hpp"
#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/controller/ddc_controller.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/refit.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/ddcnet/arx.hpp"
#include "ddc/experiment/atomic_file.hpp"
#include "ddc/experiment/model_comparison.hpp"
#include "ddc/experiment/predictive_runs.hpp"
#include "ddc/plant/plant.hpp"

namespace ddc::experiment {
namespace {

// Stream numbers of Seeds::derive; fixed forever so a seed keeps its meaning.
constexpr std::uint64_t kExplorationPlantStream = 1;
constexpr std::uint64_t kExplorerStream = 2;
constexpr std::uint64_t kTrainingStream = 3;
constexpr std::uint64_t kOptimizerStream = 4;
constexpr std::uint64_t kScheduleStream = 5;
constexpr std::uint64_t kAcquisitionStream = 6;
constexpr std::uint64_t kRefitStream = 300;  // + target index
constexpr std::uint64_t kEvaluationPlantStream = 100;
constexpr std::uint64_t kTuningPlantStream = 200;
constexpr std::uint64_t kTuningRealisationStream = 1000;  // + stride × realisation + target index
constexpr std::uint64_t kTuningRealisationStride = 1000;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

void say(const Progress& progress, const std::string& line) {
  if (progress) progress(line);
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw OutputError(path + ": cannot read back");
  std::string bytes(static_cast<std::size_t>(in.tellg()), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
    throw OutputError(path + ": cannot read back");
  }
  return bytes;
}

void write_stream(const std::string& path, const std::vector<ddcnet::StreamRow>& rows) {
  ddcnet::StreamCsvWriter writer(path);
  for (const ddcnet::StreamRow& row : rows) writer.append(row);
}


std::string describe_metrics(const RunMetrics& m, const std::vector<double>& bands) {
  std::string line;
  for (std::size_t b = 0; b < bands.size(); ++b) {
    line += " T_conv(" + std::to_string(std::lround(bands[b] * 100.0)) + "%) " +
            (m.t_conv_s[b] ? fixed(*m.t_conv_s[b], 2) + " s" : std::string("never"));
  }
  line += ", overshoot " + fixed(m.overshoot_pct, 1) + " %, command TV " +
          fixed(m.command_tv_deg, 1) + " deg";
  return line;
}

ddcnet::NetworkShape network_shape(const ExperimentConfig& config) {
  ddcnet::NetworkShape shape;  // command_dim 1, output_dim 1: the paper's pedal task
  shape.horizon = config.horizon;
  shape.hidden = config.hidden;
  shape.state_layout.past_commands = config.past_commands;
  shape.state_layout.past_speeds = config.past_speeds;
  shape.state_dim = shape.state_layout.state_dim();
  shape.output_mode = config.delta_output ? ddcnet::OutputMode::kDelta : ddcnet::OutputMode::kAbsolute;
  return shape;
}

/// What the exploration's data covers, by speed band and command bin (issue 7).
control::Coverage stream_coverage(const std::vector<ddcnet::StreamRow>& rows, const ExperimentConfig& config) {
  std::vector<double> speeds, commands;
  for (const ddcnet::StreamRow& row : rows) {
    speeds.push_back(row.velocity_kmh);
    commands.push_back(row.command_deg);
  }
  control::CoverageParams params;
  params.horizon = config.horizon;
  params.history_ticks = std::max(config.past_commands, config.past_speeds);
  return control::coverage(speeds, commands, params);
}

std::string coverage_line(const std::string& what, const control::Coverage& coverage, const std::string& file) {
  std::ostringstream line;
  const control::Histogram& w = coverage.window_speed_kmh;
  line << what << ": " << coverage.windows << " windows by speed band [km/h]";
  for (std::size_t i = 0; i < w.counts.size(); ++i) {
    line << ' ' << format_number(w.edges[i]) << '-' << format_number(w.edges[i + 1]) << ':' << w.counts[i];
  }
  line << " above:" << w.above << " -> " << file;
  return line.str();
}

/// The model DDC would use, trained on @p stream with the experiment's training (an ensemble
/// of training.ensemble_members; the ARX part first when training.arx).
ddcnet::Ensemble train_like_the_experiment(const std::vector<ddcnet::StreamRow>& stream, const ExperimentConfig& config,
                                           const Seeds& seeds, const std::string& dataset_id) {
  const ddcnet::NetworkShape shape = network_shape(config);
  ddcnet::TrainOptions options;
  options.seed = seeds.training();
  options.epochs = config.training_epochs;
  options.dataset_id = dataset_id;
  if (config.arx) {
    ddcnet::ArxFitOptions arx_options;
    arx_options.ridge = config.arx_ridge;
    arx_options.test_fraction = options.test_fraction;
    return ddcnet::train_structured_ensemble(stream, shape, options, config.ensemble_members, arx_options).ensemble();
  }
  return ddcnet::make_ensemble(ddcnet::train_ensemble(stream, shape, options, config.ensemble_members));
}

/// Issue 12 item 3: the scheduled exploration for the budget's first part, a model trained on
/// it, then the active dwells (controller::ActiveExplorer) — one episode on one plant.
/// Writes exploration_active.yaml (the candidates' spreads and the dwells) and
/// exploration_coverage_before_active.yaml (the first part's coverage).
struct ActivePart {
  Episode episode;
  double switch_s = 0;
  int dwells = 0;
};

ActivePart run_active_exploration(plant::Plant& plant, const control::ScheduledExplorerParams& scheduled,
                                  const ExperimentConfig& config, const Seeds& seeds,
                                  const muscle::MuscleCommandMapper& mapper, const EpisodeSpec& spec,
                                  const std::string& dir, const Progress& progress) {
  controller::ActiveAcquisitionParams active = config.exploration_active;
  active.seed = seeds.acquisition();
  std::vector<ddcnet::StreamRow> first_part;
  const auto fit = [&](const std::vector<ddcnet::StreamRow>& rows) {
    first_part = rows;
    return train_like_the_experiment(rows, config, seeds,
                                     "exploration first part (" + std::to_string(rows.size()) + " rows)");
  };
  controller::ActiveExplorer explorer(scheduled, active, config.exploration_duration_s, fit);
  ActivePart part;
  std::vector<double> targets;  // the target each tick followed: the schedule's, then the dwell's
  part.episode = run_episode(plant, explorer, mapper, spec,
                             [&](const ddcnet::StreamRow&) { targets.push_back(explorer.current_target_kmh()); });
  for (std::size_t i = 0; i < part.episode.rows.size(); ++i) part.episode.rows[i].target_kmh = targets[i];
  part.switch_s = explorer.switch_s();
  part.dwells = static_cast<int>(explorer.dwells().size());

  std::ostringstream yaml;
  yaml << "# Issue 12 item 3: the exploration's active part (controller::ActiveExplorer)\n"
       << "switch_s: " << format_number(explorer.switch_s()) << "\n"
       << "fraction: " << format_number(active.fraction) << "\n"
       << "candidates:  # level [km/h], mean rms ensemble spread there [km/h] (model of the first part)\n";
  for (const auto& [level, spread] : explorer.candidate_spreads()) {
    yaml << "  - {level_kmh: " << format_number(level) << ", spread_kmh: " << format_number(spread) << "}\n";
  }
  yaml << "dwells:\n";
  for (const controller::ActiveDwell& d : explorer.dwells()) {
    yaml << "  - {start_s: " << format_number(d.start_s) << ", level_kmh: " << format_number(d.level_kmh)
         << ", command_deg: " << format_number(d.command_deg) << ", spread_kmh: " << format_number(d.spread_kmh)
         << ", score_kmh: " << format_number(d.score_kmh) << "}\n";
  }
  write_file_atomically(dir + "exploration_active.yaml", yaml.str());
  std::string levels;
  for (const controller::ActiveDwell& d : explorer.dwells()) levels += (levels.empty() ? "" : ", ") + format_number(d.level_kmh);
  say(progress, "active exploration: model of the first " + fixed(explorer.switch_s(), 1) + " s, dwells at [" + levels +
                    "] km/h -> " + dir + "exploration_active.yaml");
  const control::Coverage before = stream_coverage(first_part, config);
  write_file_atomically(dir + "exploration_coverage_before_active.yaml",
                        "exploration_mode: scheduled (first part)\n" + before.to_yaml());
  say(progress, coverage_line("coverage before the active part", before,
                              dir + "exploration_coverage_before_active.yaml"));
  return part;
}

/// Closed-loop refit during one DDC run (issue 7 item 4): after every tick whose run time
/// reaches the next period, refits on exploration + the run's rows so far and, when the
/// candidate wins on the held-out newest rows, swaps it into the controller. Synchronous, so
/// the model in use changes only between ticks. Logs each refit as a row of csv.
class RunRefitter {
 public:
  RunRefitter(const RefitConfig& config, const std::vector<ddcnet::StreamRow>& exploration,
              const ddcnet::Model& initial, std::uint64_t seed)
      : config_(config), exploration_(exploration), current_(initial), seed_(seed) {}

  void on_tick(const ddcnet::StreamRow& row, controller::DdcController& ddc) {
    rows_.push_back(row);
    if (row.time_s + 1e-9 < next_s_) return;
    next_s_ += config_.period_s;
    ddcnet::RefitOptions options;
    options.training.seed = seed_ + static_cast<std::uint64_t>(due_);
    options.training.epochs = config_.epochs;
    options.training.dataset_id = "exploration.csv+run@" + format_number(row.time_s);
    options.window_s = config_.window_s;
    options.holdout_fraction = config_.holdout_fraction;
    options.margin = config_.margin;
    options.min_holdout_windows = config_.min_windows;
    options.min_train_windows = config_.min_windows;
    ++due_;
    const ddcnet::RefitResult r = ddcnet::refit(exploration_, rows_, current_, options);
    if (r.candidate) ++trained_;
    if (r.outcome == ddcnet::RefitOutcome::kAccepted) {
      ++accepted_;
      ddc.set_model(*r.candidate);
      current_ = *r.candidate;
    }
    csv_ += format_number(row.time_s) + "," + ddcnet::to_string(r.outcome) + "," +
            std::to_string(r.recent_rows) + "," + std::to_string(r.recent_train_windows) + "," +
            std::to_string(r.holdout_windows) + "," + loss_text(r.current_loss_kmh2) + "," +
            loss_text(r.candidate_loss_kmh2) + "\n";
  }

  /// Empty for a refit that trained nothing (the losses are NaN).
  static std::string loss_text(double loss) { return std::isfinite(loss) ? format_number(loss) : ""; }

  std::string csv() const {
    return "time_s,outcome,recent_rows,train_windows,holdout_windows,current_loss_kmh2,"
           "candidate_loss_kmh2\n" + csv_;
  }
  std::string summary() const {
    return std::to_string(due_) + " due, " + std::to_string(trained_) + " trained, " +
           std::to_string(accepted_) + " accepted";
  }

 private:
  RefitConfig config_;
  const std::vector<ddcnet::StreamRow>& exploration_;
  ddcnet::Model current_;
  std::uint64_t seed_;
  std::vector<ddcnet::StreamRow> rows_;
  double next_s_ = config_.period_s;
  int due_ = 0, trained_ = 0, accepted_ = 0;
  std::string csv_;
};

}  // namespace

std::uint64_t Seeds::derive(std::uint64_t stream) const {
  return splitmix64(master_ ^ splitmix64(stream));
}
std::uint64_t Seeds::exploration_plant() const { return derive(kExplorationPlantStream); }
std::uint64_t Seeds::explorer() const { return derive(kExplorerStream); }
std::uint64_t Seeds::training() const { return derive(kTrainingStream); }
std::uint64_t Seeds::optimizer() const { return derive(kOptimizerStream); }
std::uint64_t Seeds::schedule() const { return derive(kScheduleStream); }
std::uint64_t Seeds::acquisition() const { return derive(kAcquisitionStream); }
std::uint64_t Seeds::evaluation_plant(std::size_t index) const {
  return derive(kEvaluationPlantStream + index);
}
std::uint64_t Seeds::tuning_plant(std::size_t index, std::size_t realisation) const {
  if (realisation == 0) return derive(kTuningPlantStream + index);
  return derive(kTuningRealisationStream + kTuningRealisationStride * realisation + index);
}

std::string run_name(std::string_view controller, double target_kmh) {
  return std::string(controller) + "_" + format_number(target_kmh) + "kmh";
}

void write_frames(const std::string& path, const Episode& episode) {
  std::string text = "time_s,speed_kmh,joint_encoder_deg,command_deg\n";
  for (std::size_t i = 0; i < episode.frame_time_s.size(); ++i) {
    text += format_number(episode.frame_time_s[i]) + "," + format_number(episode.frame_speed_kmh[i]) +
            "," + format_number(episode.frame_ankle_deg[i]) + "," +
            format_number(episode.frame_command_deg[i]) + "\n";
  }
  write_file_atomically(path, text);
}

RunMetrics compute_metrics(const Episode& episode, std::string controller, double target_kmh,
                           const std::vector<double>& bands) {
  RunMetrics m;
  m.controller = std::move(controller);
  m.target_kmh = target_kmh;
  const std::span<const double> t(episode.frame_time_s);
  const std::span<const double> v(episode.frame_speed_kmh);
  for (double band : bands) m.t_conv_s.push_back(control::t_conv(t, v, target_kmh, band));
  m.overshoot_pct = control::overshoot_pct(v, target_kmh);
  const double widest = *std::max_element(bands.begin(), bands.end());
  m.rms_kmh = control::rms_after_convergence_kmh(t, v, target_kmh, widest);
  const std::vector<double> commands = episode.commands_deg();
  m.command_tv_deg = control::total_variation(commands);
  return m;
}

plant::Plant make_plant(const ExperimentSetup& setup, std::uint64_t seed) {
  return plant::Plant(setup.plant, seed);
}

EpisodeSpec make_spec(const ExperimentSetup& setup, double duration_s, double target_kmh) {
  EpisodeSpec spec;
  spec.duration_s = duration_s;
  spec.control_period_s = setup.controller.control_period_s();
  spec.target_kmh = target_kmh;
  spec.plant_dt_s = setup.plant.sim.dt;
  return spec;
}

muscle::MuscleCommandMapper ExperimentSetup::mapper() const {
  return muscle::MuscleCommandMapper(
      table, std::vector<double>(plant.muscles.pretension.begin(), plant.muscles.pretension.end()));
}

ExperimentResult run_experiment(const ExperimentSetup& setup, const std::string& out_dir,
                                const Progress& progress) {
  const ExperimentConfig& config = setup.experiment;
  check_controller_list(config.controllers);
  const Seeds seeds(config.seed);
  const std::string dir = out_dir.empty() || out_dir.back() == '/' ? out_dir : out_dir + "/";
  const muscle::MuscleCommandMapper mapper = setup.mapper();
  Episode exploration;
  std::optional<ActivePart> active_part;

  // 1. Random exploration: the only robot time DDC needs.
  {
    control::RandomExplorerParams params = setup.controller.random;
    params.seed = seeds.explorer();
    plant::Plant plant = make_plant(setup, seeds.exploration_plant());
    const EpisodeSpec spec =
        make_spec(setup, config.exploration_duration_s, config.exploration_target_kmh);
    std::string what;
    if (config.exploration_mode == "scheduled") {
      control::ScheduledExplorerParams scheduled;
      scheduled.random = params;
      scheduled.schedule = config.exploration_schedule;
      scheduled.schedule.budget_s = config.exploration_duration_s;
      scheduled.schedule.seed = seeds.schedule();
      scheduled.release_at_rest = config.exploration_release_at_rest;
      scheduled.level_start_deg_per_kmh = config.exploration_level_start_deg_per_kmh;
      if (config.exploration_active.enabled) {
        active_part = run_active_exploration(plant, scheduled, config, seeds, mapper, spec, dir, progress);
        exploration = std::move(active_part->episode);
        what = "scheduled targets, then " + std::to_string(active_part->dwells) + " active dwells from " +
               fixed(active_part->switch_s, 1) + " s";
      } else {
        control::ScheduledExplorer explorer(scheduled);
        exploration = run_episode(plant, explorer, mapper, spec);
        // The stream records the target each tick followed: the schedule's, not spec.target_kmh.
        const double t0 = exploration.rows.empty() ? 0.0 : exploration.rows.front().time_s;
        for (ddcnet::StreamRow& row : exploration.rows) row.target_kmh = explorer.target_at(row.time_s - t0);
        what = "scheduled targets (" + std::to_string(explorer.schedule().size()) + " segments)";
      }
    } else {
      control::RandomExplorer explorer(params);
      exploration = run_episode(plant, explorer, mapper, spec);
      what = "v_target " + fixed(config.exploration_target_kmh, 1) + " km/h";
    }
    write_stream(dir + "exploration.csv", exploration.rows);
    write_frames(dir + "exploration_frames.csv", exploration);
    const auto [lo, hi] = std::minmax_element(exploration.frame_speed_kmh.begin(),
                                              exploration.frame_speed_kmh.end());
    say(progress, "exploration: " + fixed(config.exploration_duration_s, 1) + " s, " +
                      std::to_string(exploration.rows.size()) + " samples, " + what + ", speed " +
                      fixed(*lo, 2) + " .. " + fixed(*hi, 2) + " km/h -> " + dir +
                      "exploration.csv");

    // What the data covers (beyond the paper, issue 7): printed and stored beside the dataset.
    const control::Coverage coverage = stream_coverage(exploration.rows, config);
    write_file_atomically(dir + "exploration_coverage.yaml",
                          "exploration_mode: " + config.exploration_mode +
                              (config.exploration_active.enabled ? " + active" : "") + "\n" + coverage.to_yaml());
    say(progress, coverage_line("exploration coverage", coverage, dir + "exploration_coverage.yaml"));
  }

  // 2. Training on the recorded CSV, as the offline trainer would read it.
  if (config.ensemble_members > 1 && config.refit.enabled) {
    throw std::invalid_argument("training.ensemble_members = " + std::to_string(config.ensemble_members) +
                                " with refit.enabled: refit of an ensemble is not supported");
  }
  if (config.arx && config.refit.enabled) {
    throw std::invalid_argument("training.arx with refit.enabled: refit of a structured model is not supported");
  }
  std::vector<ddcnet::Model> ensemble_members;
  std::optional<ddcnet::ArxModel> arx;
  ddcnet::TrainResult training = [&] {
    const std::string csv_path = dir + "exploration.csv";
    const std::vector<ddcnet::StreamRow> stream =
        ddcnet::read_stream_csv(csv_path, static_cast<std::size_t>(config.horizon) + 1);
    const ddcnet::NetworkShape shape = network_shape(config);
    ddcnet::TrainOptions options;
    options.seed = seeds.training();
    options.epochs = config.training_epochs;
    char id[32];
    std::snprintf(id, sizeof id, "%016llx",
                  static_cast<unsigned long long>(ddcnet::fnv1a64(read_file(csv_path))));
    options.dataset_id = "exploration.csv:" + std::string(id);
    const int every = config.progress_every_epochs;
    const int epochs = config.training_epochs;
    double best_loss = 0;
    int best_epoch = 0;
    const auto on_epoch = [&](const ddcnet::EpochReport& report) {
      if (report.best) {
        best_loss = report.test_loss;
        best_epoch = report.epoch;
      }
      if (report.epoch % every == 0 || report.epoch == epochs) {
        say(progress, "training: epoch " + std::to_string(report.epoch) + "/" +
                          std::to_string(epochs) + " train " + fixed(report.train_loss, 4) +
                          " test " + fixed(report.test_loss, 4) + " (best " + fixed(best_loss, 4) +
                          " at " + std::to_string(best_epoch) + ")");
      }
    };
    if (config.arx) {
      // Issue 12: the ARX part in closed form, then every member on its residual.
      const ddcnet::Windows windows = ddcnet::make_windows(stream, shape);
      ddcnet::ArxFitOptions arx_options;
      arx_options.ridge = config.arx_ridge;
      arx_options.test_fraction = options.test_fraction;
      arx = ddcnet::fit_arx(windows, shape, arx_options);
      ddcnet::NetworkShape residual_shape = shape;
      residual_shape.output_mode = ddcnet::OutputMode::kAbsolute;  // the residual, not a level
      const ddcnet::Windows residual = ddcnet::residual_windows(windows, *arx);
      ddcnet::TrainResult trained = ddcnet::train(residual, residual_shape, options, on_epoch);
      ensemble_members.push_back(trained.model);
      for (int k = 1; k < config.ensemble_members; ++k) {
        ddcnet::TrainOptions member = options;
        member.seed = options.seed + static_cast<std::uint64_t>(k);
        ensemble_members.push_back(ddcnet::train(residual, residual_shape, member).model);
      }
      const ddcnet::Ensemble structured(ensemble_members, *arx);
      ddcnet::save_ensemble(structured, dir + "model.ddcnet");
      // Item 1's comparison: the network alone (same shape, seed and data) on the same windows.
      const ddcnet::TrainResult alone = ddcnet::train(windows, shape, options);
      const ModelComparison comparison = compare_models(
          windows, options.test_fraction, ddcnet::Ensemble(alone.model), *arx, structured);
      write_file_atomically(dir + "model_comparison.csv", comparison.to_csv());
      say(progress, "training: ARX part (ridge " + format_number(config.arx_ridge) + ") + " +
                        std::to_string(config.ensemble_members) + " residual network(s), test loss " +
                        fixed(trained.best_test_loss, 4) + " -> " + dir + "model.ddcnet; " +
                        comparison.summary() + " -> " + dir + "model_comparison.csv");
      return trained;
    }
    ddcnet::TrainResult trained = ddcnet::train(stream, shape, options, on_epoch);
    ddcnet::save_model(trained.model, dir + "model.ddcnet");
    // Beyond the paper: more members with the next seeds (member 0 is the model above).
    ensemble_members.push_back(trained.model);
    for (int k = 1; k < config.ensemble_members; ++k) {
      ddcnet::TrainOptions member = options;
      member.seed = options.seed + static_cast<std::uint64_t>(k);
      ddcnet::TrainResult extra = ddcnet::train(stream, shape, member);
      const std::string path = dir + "model_member" + std::to_string(k) + ".ddcnet";
      ddcnet::save_model(extra.model, path);
      say(progress, "training: ensemble member " + std::to_string(k) + ", test loss " +
                        fixed(extra.best_test_loss, 4) + " -> " + path);
      ensemble_members.push_back(std::move(extra.model));
    }
    say(progress, "training: kept epoch " + std::to_string(trained.best_epoch) + ", test loss " +
                      fixed(trained.best_test_loss, 4) + " on " +
                      std::to_string(trained.train_windows) + " train / " +
                      std::to_string(trained.test_windows) + " test windows -> " + dir +
                      "model.ddcnet");
    return trained;
  }();

  // 3. Evaluation: every controller at every target, each from rest on a fresh plant.
  ExperimentResult result{std::move(exploration), std::move(training), {}, {}};
  result.table.band_fractions = config.bands;
  controller::DdcParams ddc_params = setup.controller.ddc;
  ddc_params.optimizer.seed = seeds.optimizer();
  control::Pid1 pid1(setup.controller.pid1);
  control::Pid2 pid2(setup.controller.pid2);
  controller::DdcController ddc(arx ? ddcnet::Ensemble(std::move(ensemble_members), *arx)
                                    : ddcnet::Ensemble(std::move(ensemble_members)),
                                ddc_params);
  // Issue 12: the uncertainty and the trust gate in the solutions CSV (only when used, so the
  // paper's files are unchanged).
  const bool log_trust = ddc_params.trust.enabled || config.arx;
  // Issue 17: SPC and DeePC from the same exploration stream, read back as DDC's training was.
  const PredictiveControllers predictive = make_predictive_controllers(setup, dir, progress);
  std::vector<control::Controller*> controllers;
  for (const std::string& name : config.controllers) {
    if (name == "pid1") controllers.push_back(&pid1);
    if (name == "pid2") controllers.push_back(&pid2);
    if (name == "ddc") controllers.push_back(&ddc);
    if (name == "spc" && predictive.spc) controllers.push_back(predictive.spc.get());
    if (name == "deepc" && predictive.deepc) controllers.push_back(predictive.deepc.get());
  }
  for (std::size_t ti = 0; ti < config.targets_kmh.size(); ++ti) {
    const double target = config.targets_kmh[ti];
    for (control::Controller* controller : controllers) {
      plant::Plant plant = make_plant(setup, seeds.evaluation_plant(ti));
      RunRecord run;
      run.name = run_name(controller->name(), target);
      // What DDC optimized at each tick: its predictions s_{t+1}, s_{t+N}, offset and loss.
      std::string solutions = "time_s,predicted_next_kmh,predicted_last_kmh,offset_kmh,loss";
      solutions += log_trust ? ",spread_kmh,residual_kmh,uncertainty_kmh,trust_closed,fallback_weight,"
                               "optimizer_command_deg\n"
                             : "\n";
      long ticks = 0, closed_ticks = 0;
      const TickObserver log_solution = [&](const ddcnet::StreamRow& row) {
        const controller::DdcController::Solution& s = ddc.last_solution();
        solutions += format_number(row.time_s) + "," + format_number(s.predicted_kmh.front()) +
                     "," + format_number(s.predicted_kmh.back()) + "," +
                     format_number(s.offset_kmh) + "," + format_number(s.loss);
        if (log_trust) {
          const controller::TrustDecision& g = s.trust;
          double sum_sq = 0;
          for (double v : s.spread_kmh) sum_sq += v * v;
          const double spread = s.spread_kmh.empty() ? 0.0 : std::sqrt(sum_sq / static_cast<double>(s.spread_kmh.size()));
          solutions += "," + format_number(spread) + "," + format_number(g.residual_kmh) + "," +
                       format_number(g.uncertainty_kmh) + "," + (g.closed ? "1" : "0") + "," +
                       format_number(g.fallback_weight) + "," + format_number(s.optimizer_command_deg);
        }
        solutions += "\n";
        ++ticks;
        if (s.trust.closed) ++closed_ticks;
      };
      const bool is_ddc = controller == &ddc;
      // Closed-loop refit (off by default): each DDC run starts from the exploration model.
      std::optional<RunRefitter> refitter;
      if (is_ddc && config.refit.enabled) {
        ddc.set_model(result.training.model);
        refitter.emplace(config.refit, result.exploration.rows, result.training.model,
                         splitmix64(seeds.training() ^ splitmix64(kRefitStream + ti)));
      }
      const TickObserver on_tick = [&](const ddcnet::StreamRow& row) {
        log_solution(row);
        if (refitter) refitter->on_tick(row, ddc);
      };
      const auto* mpc = dynamic_cast<const control::PredictiveController*>(controller);
      std::string mpc_solutions = kPredictiveSolutionsHeader;
      const TickObserver log_mpc = [&](const ddcnet::StreamRow& row) { append_solution(mpc_solutions, row, *mpc); };
      run.episode = run_episode(plant, *controller, mapper,
                                make_spec(setup, config.run_duration_s, target),
                                is_ddc ? on_tick : (mpc ? log_mpc : TickObserver{}));
      if (is_ddc) write_file_atomically(dir + run.name + "_solutions.csv", solutions);
      if (mpc) write_file_atomically(dir + run.name + "_solutions.csv", mpc_solutions);
      if (refitter) {
        write_file_atomically(dir + run.name + "_refits.csv", refitter->csv());
        say(progress, "run " + run.name + ": refit " + refitter->summary() + " -> " + dir +
                          run.name + "_refits.csv");
      }
      run.metrics = compute_metrics(run.episode, std::string(controller->name()), target,
                                    config.bands);
      if (is_ddc && ddc_params.adapt.enabled) {
        // Issue 12 item 4: what the online adaptation did during this run (the next run's
        // reset() starts again from the trained model).
        const controller::AdaptationStats& a = ddc.adaptation();
        say(progress, "run " + run.name + ": online adaptation " + std::to_string(a.accepted) + " of " +
                          std::to_string(a.attempts) + " updates accepted, " + std::to_string(a.skipped) +
                          " skipped; last " + a.last);
      }
      if (is_ddc && ddc_params.trust.enabled && ticks > 0) {
        run.metrics.trust_closed_fraction = static_cast<double>(closed_ticks) / static_cast<double>(ticks);
      }
      write_stream(dir + run.name + ".csv", run.episode.rows);
      write_frames(dir + run.name + "_frames.csv", run.episode);
      say(progress, "run " + run.name + ":" + describe_metrics(run.metrics, config.bands));
      result.table.runs.push_back(run.metrics);
      result.runs.push_back(std::move(run));
    }
  }

  write_file_atomically(dir + "results.json", results_json(result.table));
  write_file_atomically(dir + "results.csv", results_csv(result.table));
  say(progress, "results: " + dir + "results.json, " + dir + "results.csv");
  return result;
}

}  // namespace ddc::experiment
