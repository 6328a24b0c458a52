#include "ddc/experiment/tune_pid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>

#include "ddc/control/metrics.hpp"
#include "ddc/experiment/parallel.hpp"
#include "ddc/plant/plant.hpp"

namespace ddc::experiment {
namespace {

using Evaluator = std::function<Evaluation(const std::vector<double>& gains)>;

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string describe_gains(const std::vector<GainAxis>& axes, const std::vector<double>& gains) {
  std::string text;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    text += (i ? ", " : "") + axes[i].name + " = " + fixed(gains[i], 4);
  }
  return text;
}

std::vector<double> grid_values(const GainAxis& axis, int points) {
  std::vector<double> values;
  if (axis.include_zero) values.push_back(0.0);
  const double ratio = std::log(axis.max / axis.min);
  for (int i = 0; i < points; ++i) {
    values.push_back(axis.min * std::exp(ratio * i / (points - 1)));
  }
  return values;
}

/// Runs @p controller once per target on each of the tune_noise_realisations plant-noise
/// realisations and scores it: the mean cost, the worst T_conv, oscillating if any run is.
Evaluation evaluate(const ExperimentSetup& setup, control::Controller& controller,
                    std::vector<double> gains) {
  const ExperimentConfig& config = setup.experiment;
  const Seeds seeds(config.seed);
  Evaluation e;
  e.gains = std::move(gains);
  e.t_conv_s.assign(config.targets_kmh.size() * config.bands.size(), 0.0);
  double total_cost = 0;
  for (int r = 0; r < config.tune_noise_realisations; ++r) {
    for (std::size_t ti = 0; ti < config.targets_kmh.size(); ++ti) {
      const double target = config.targets_kmh[ti];
      plant::Plant plant = make_plant(setup, seeds.tuning_plant(ti, static_cast<std::size_t>(r)));
      const Episode episode = run_episode(plant, controller, setup.mapper(),
                                          make_spec(setup, config.run_duration_s, target));
      for (std::size_t bi = 0; bi < config.bands.size(); ++bi) {
        const std::optional<double> t =
            control::t_conv(episode.frame_time_s, episode.frame_speed_kmh, target, config.bands[bi]);
        total_cost += t ? *t : config.never_converged_cost_s();
        std::optional<double>& worst = e.t_conv_s[ti * config.bands.size() + bi];
        if (!t) {
          worst.reset();
        } else if (worst) {
          worst = std::max(*worst, *t);
        }
      }
      if (error_sign_changes(episode, target, config.oscillation,
                             setup.plant.sensors.speed_noise_kmh) >=
          config.oscillation.max_crossings) {
        e.oscillating = true;
      }
    }
  }
  e.cost = e.oscillating ? std::numeric_limits<double>::infinity()
                         : total_cost / config.tune_noise_realisations;
  return e;
}

/// Gain sets a search evaluates at most: the full grid plus, per refinement round, up to
/// two tries per axis.
std::size_t planned_candidates(const std::vector<GainAxis>& axes, const ExperimentConfig& config) {
  std::size_t grid = 1;
  for (const GainAxis& axis : axes) grid *= grid_values(axis, config.tune_grid_points).size();
  return grid + static_cast<std::size_t>(config.tune_refine_rounds) * axes.size() * 2;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// The progress groups of one controller's search: the grid, then each refinement round.
void plan_search(std::vector<SweepProgress::Planned>& plan, const std::string& controller,
                 const std::vector<GainAxis>& axes, const ExperimentConfig& config);

std::size_t runs_per_candidate(const ExperimentConfig& config) {
  return config.targets_kmh.size() * static_cast<std::size_t>(config.tune_noise_realisations);
}

void plan_search(std::vector<SweepProgress::Planned>& plan, const std::string& controller,
                 const std::vector<GainAxis>& axes, const ExperimentConfig& config) {
  const std::size_t grid = planned_candidates(axes, config) -
                             static_cast<std::size_t>(config.tune_refine_rounds) * axes.size() * 2;
  plan.push_back({controller + " grid", grid * runs_per_candidate(config)});
  for (int round = 0; round < config.tune_refine_rounds; ++round) {
    plan.push_back({controller + " round", axes.size() * 2 * runs_per_candidate(config)});
  }
}

/// The search both controllers get: the full grid, then coordinate refinement around the
/// best grid point with the log step halved each round. Every gain set is evaluated once
/// (cached). The gain sets of one batch (the grid; one axis's tries) are independent and run
/// on @p jobs threads, then are considered in batch order, so the result is the same for
/// every @p jobs.
TuneOutcome search(const std::string& controller, const std::vector<GainAxis>& axes,
                   const ExperimentConfig& config, const Evaluator& evaluator, int jobs,
                   SweepProgress& progress, std::size_t& group) {
  TuneOutcome outcome;
  outcome.controller = controller;
  outcome.axes = axes;
  std::map<std::vector<double>, Evaluation> seen;
  bool have_best = false;
  const auto consider_batch = [&](const std::vector<std::vector<double>>& batch) {
    std::vector<std::vector<double>> fresh;
    for (const std::vector<double>& gains : batch) {
      if (!seen.contains(gains) && std::find(fresh.begin(), fresh.end(), gains) == fresh.end()) {
        fresh.push_back(gains);
      }
    }
    std::vector<Evaluation> evaluations(fresh.size());
    parallel_for(fresh.size(), jobs, [&](std::size_t i) { evaluations[i] = evaluator(fresh[i]); });
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      const auto it = seen.emplace(fresh[i], std::move(evaluations[i])).first;
      ++outcome.candidates;
      outcome.runs += static_cast<int>(runs_per_candidate(config));
      if (it->second.oscillating) ++outcome.rejected_oscillating;
      // Strictly better only: ties keep the earlier (grid-order) candidate, deterministically.
      if (!have_best || it->second.cost < outcome.best.cost) {
        outcome.best = it->second;
        have_best = true;
      }
    }
    return fresh.size() * runs_per_candidate(config);
  };

  // 1. Grid: every combination, odometer order.
  std::vector<std::vector<double>> grids;
  for (const GainAxis& axis : axes) grids.push_back(grid_values(axis, config.tune_grid_points));
  std::vector<std::vector<double>> grid;
  std::vector<std::size_t> index(axes.size(), 0);
  for (bool more = true; more;) {
    std::vector<double> gains(axes.size());
    for (std::size_t i = 0; i < axes.size(); ++i) gains[i] = grids[i][index[i]];
    grid.push_back(std::move(gains));
    more = false;
    for (std::size_t i = axes.size(); i-- > 0;) {
      if (++index[i] < grids[i].size()) {
        more = true;
        break;
      }
      index[i] = 0;
    }
  }
  const auto grid_start = std::chrono::steady_clock::now();
  const std::size_t grid_runs = consider_batch(grid);
  progress.finished(group++, controller + " grid of " + std::to_string(outcome.candidates) +
                        " gain sets, best cost " + fixed(outcome.best.cost, 2) + " s at " +
                        describe_gains(axes, outcome.best.gains),
                    grid_runs, seconds_since(grid_start));

  // 2. Coordinate search: per axis, try one log step up and down from the best.
  std::vector<double> log_steps;  // grid spacing of each axis, halved every round
  for (const GainAxis& axis : axes) {
    log_steps.push_back(std::log(axis.max / axis.min) / (config.tune_grid_points - 1));
  }
  for (int round = 0; round < config.tune_refine_rounds; ++round) {
    const auto round_start = std::chrono::steady_clock::now();
    std::size_t round_runs = 0;
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const GainAxis& axis = axes[i];
      log_steps[i] /= 2.0;
      const std::vector<double> centre = outcome.best.gains;
      const double g = centre[i];
      std::vector<double> tries;
      if (g == 0.0) {
        tries.push_back(axis.min);  // the smallest non-zero value the axis allows
      } else {
        tries.push_back(std::min(axis.max, g * std::exp(log_steps[i])));
        const double down = g * std::exp(-log_steps[i]);
        tries.push_back(down >= axis.min ? down : (axis.include_zero ? 0.0 : axis.min));
      }
      std::vector<std::vector<double>> batch;
      for (double value : tries) {
        batch.push_back(centre);
        batch.back()[i] = value;
      }
      round_runs += consider_batch(batch);
    }
    progress.finished(group++, controller + " refinement round " + std::to_string(round + 1) + "/" +
                          std::to_string(config.tune_refine_rounds) + ", " +
                          std::to_string(outcome.candidates) + " gain sets, best cost " +
                          fixed(outcome.best.cost, 2) + " s at " +
                          describe_gains(axes, outcome.best.gains),
                      round_runs, seconds_since(round_start));
  }
  outcome.robot_time_s = outcome.runs * config.run_duration_s;
  return outcome;
}

control::Pid1Params with_gains(control::Pid1Params p, const std::vector<double>& g) {
  p.kp = g.at(0);
  p.ki = g.at(1);
  p.kd = g.at(2);
  return p;
}

control::Pid2Params with_gains(control::Pid2Params p, const std::vector<double>& g) {
  p.kp = g.at(0);
  p.kd = g.at(1);
  p.t_delay_s = g.at(2);
  return p;
}

}  // namespace

int error_sign_changes(const Episode& episode, double target_kmh, const OscillationRule& rule,
                       double speed_noise_kmh) {
  if (episode.frame_time_s.empty()) return 0;
  const double start_s = episode.frame_time_s.back() - rule.window_s;
  const double band =
      std::max(rule.hysteresis_fraction * target_kmh, rule.noise_sigmas * speed_noise_kmh);
  int side = 0;  // +1 above the band, −1 below, 0 not yet left it
  int changes = 0;
  for (std::size_t i = 0; i < episode.frame_time_s.size(); ++i) {
    if (episode.frame_time_s[i] < start_s) continue;
    const double error = episode.frame_speed_kmh[i] - target_kmh;
    const int now = error > band ? 1 : (error < -band ? -1 : 0);
    if (now != 0 && now != side) {
      if (side != 0) ++changes;
      side = now;
    }
  }
  return changes;
}

// Ranges wide enough that no optimum sits on the edge for the reference plant; the grid is
// identical in size for both controllers (5 × 5 × 6 by default) so neither is searched harder.
std::vector<GainAxis> pid1_axes() {
  return {{"pid1.kp", 0.2, 10.0, false},   // deg per km/h
          {"pid1.ki", 0.02, 4.0, false},   // deg per km/h s
          {"pid1.kd", 0.05, 5.0, true}};   // deg per km/h/s
}

std::vector<GainAxis> pid2_axes() {
  return {{"pid2.kp", 0.2, 20.0, false},    // deg/s per km/h/s
          {"pid2.kd", 0.05, 10.0, true},    // deg per km/h/s
          {"pid2.t_delay_s", 0.3, 10.0, false}};  // s
}

TuneReport tune_pid(const ExperimentSetup& setup, const Progress& progress, int jobs) {
  TuneReport report;
  const ExperimentConfig& config = setup.experiment;
  std::vector<SweepProgress::Planned> plan;
  plan_search(plan, "pid1", pid1_axes(), config);
  plan_search(plan, "pid2", pid2_axes(), config);
  SweepProgress meter("tune", std::move(plan), jobs, progress);
  std::size_t group = 0;

  // Each evaluation builds its own controller and plants; setup is only read.
  const Evaluator pid1_eval = [&](const std::vector<double>& gains) {
    control::Pid1 pid(with_gains(setup.controller.pid1, gains));
    return evaluate(setup, pid, gains);
  };
  report.pid1_outcome = search("pid1", pid1_axes(), config, pid1_eval, jobs, meter, group);
  report.pid1 = with_gains(setup.controller.pid1, report.pid1_outcome.best.gains);

  const Evaluator pid2_eval = [&](const std::vector<double>& gains) {
    control::Pid2 pid(with_gains(setup.controller.pid2, gains));
    return evaluate(setup, pid, gains);
  };
  report.pid2_outcome = search("pid2", pid2_axes(), config, pid2_eval, jobs, meter, group);
  report.pid2 = with_gains(setup.controller.pid2, report.pid2_outcome.best.gains);
  return report;
}

std::size_t planned_tune_runs(const ExperimentConfig& config) {
  return (planned_candidates(pid1_axes(), config) + planned_candidates(pid2_axes(), config)) *
         runs_per_candidate(config);
}

std::string tuned_gains_yaml(const TuneReport& report) {
  std::string out = "controller:\n  ros__parameters:\n";
  out += "    pid1:\n";
  out += "      kp: " + format_number(report.pid1.kp) + "\n";
  out += "      ki: " + format_number(report.pid1.ki) + "\n";
  out += "      kd: " + format_number(report.pid1.kd) + "\n";
  out += "    pid2:\n";
  out += "      kp: " + format_number(report.pid2.kp) + "\n";
  out += "      kd: " + format_number(report.pid2.kd) + "\n";
  out += "      t_delay_s: " + format_number(report.pid2.t_delay_s) + "\n";
  return out;
}

}  // namespace ddc::experiment
