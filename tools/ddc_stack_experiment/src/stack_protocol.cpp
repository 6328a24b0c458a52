#include "ddc/stack_experiment/stack_protocol.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <sstream>
#include <thread>

#include "ddc/core/parameter_file.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/experiment/atomic_file.hpp"
#include "ddc/experiment/cli.hpp"
#include "ddc/experiment/experiment_config.hpp"
#include "ddc/experiment/plots.hpp"
#include "ddc/experiment/protocol.hpp"
#include "ddc/stack_experiment/stack_client.hpp"

namespace ddc::stack_experiment {
namespace {

using namespace std::chrono_literals;
using experiment::ExperimentConfig;
using experiment::RunMetrics;
using experiment::Seeds;
using SteadyClock = std::chrono::steady_clock;

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

double wall_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

/// Sets @p name to @p value in @p params (replacing an earlier entry: the last one wins, as
/// in the node's own load order).
void put(std::vector<core::Parameter>& params, const std::string& name, core::ParameterValue value) {
  auto same = std::find_if(params.begin(), params.end(), [&](const core::Parameter& p) { return p.name == name; });
  if (same != params.end()) {
    same->value = std::move(value);
  } else {
    params.push_back(core::Parameter{name, std::move(value)});
  }
}

/// The `controller` entries of a parameter file as parameters to set.
std::vector<core::Parameter> controller_entries(const std::string& path) {
  std::vector<core::Parameter> out;
  for (core::ParameterOverride& o : core::load_parameter_file(path, "controller")) {
    put(out, o.parameter.name, std::move(o.parameter.value));
  }
  return out;
}

/// One DDC configuration of the protocol: its controller and trainer parameters and its
/// exploration.
struct Variant {
  std::string name;            ///< "paper" | "best"
  ExperimentConfig config;     ///< experiment.yaml with the variant's overlay
  std::string overlay_path;

  /// Whether row @p controller runs after this variant's training: the best DDC after its own,
  /// every other row after the paper's.
  bool owns(const std::string& controller) const { return (controller == "ddc_best") == (name == "best"); }
};

/// What one measured window gives: the run's Episode rebuilt from the topics, in the shape
/// of the in-process one (frame times from the start of the run).
experiment::Episode episode_from(const StackClient& stack, double t0_s, double duration_s) {
  experiment::Episode e;
  for (const Frame& f : stack.frames(t0_s, t0_s + duration_s)) {
    e.frame_time_s.push_back(f.time_s - t0_s);
    e.frame_speed_kmh.push_back(f.speed_kmh);
    e.frame_ankle_deg.push_back(f.ankle_deg);
    e.frame_command_deg.push_back(f.command_deg);
  }
  for (const Tick& t : stack.ticks(t0_s, t0_s + duration_s)) {
    ddcnet::StreamRow row;
    row.time_s = t.time_s - t0_s;
    row.velocity_kmh = t.speed_kmh;
    row.command_deg = t.command_deg;
    row.target_kmh = t.target_kmh;
    e.rows.push_back(row);
  }
  return e;
}

class Protocol {
 public:
  Protocol(const StackProtocolOptions& options, const Progress& progress, StackClient& stack)
      : o_(options), progress_(progress), stack_(stack) {}

  /// Sets the plant's noise seed and replaces the plant with a fresh one; returns the sim time
  /// of the swap, the run's t = 0.
  double fresh_plant(std::uint64_t seed) {
    stack_.set_parameters(o_.plant_sim, {{"seed", static_cast<std::int64_t>(seed)}});
    const std::string reply = stack_.trigger(o_.plant_sim + "/reset");
    const std::size_t at = reply.find("at sim time ");
    if (at == std::string::npos) throw StackError(o_.plant_sim + "/reset: unexpected reply '" + reply + "'");
    const double reset_s = std::stod(reply.substr(at + 12));
    // The reset puts the car at rest at once. To vehicle_can_adapter that is a jump no car
    // makes: it drops the speed frames until its allowance covers the jump, a few frames, which
    // at real-time factor 1 outlasts its stale timeout. The episode starts when vehicle/state
    // carries the car at rest (a sample stamped after the reset, below 1 km/h: a frame the
    // plant sent before the swap may still arrive after it), so that the controller is armed on
    // valid data.
    const auto deadline = SteadyClock::now() + o_.timeout;
    for (;;) {
      for (const auto& f : stack_.frames(reset_s, 1e12)) {
        if (f.speed_kmh < 1.0) return f.time_s;
      }
      if (SteadyClock::now() > deadline) {
        throw StackError(o_.plant_sim + "/reset at sim time " + fixed(reset_s, 3) + " s: no vehicle/state sample after it in " +
                         fixed(std::chrono::duration<double>(o_.timeout).count(), 0) + " s of wall time (vehicle_can_adapter: " +
                         stack_.diagnostic_value("vehicle_can_adapter", "message") + ")");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  /// Idle, and the controller and the trainer configured for @p v (parameters read at
  /// configure: cleanup, set, configure, activate).
  void configure_for(const Variant& v, const Seeds& seeds) {
    std::vector<core::Parameter> c = controller_entries(o_.controller_path);
    for (core::Parameter& p : controller_entries(v.overlay_path)) put(c, p.name, std::move(p.value));
    put(c, "mode", std::string("idle"));
    put(c, "target_kmh", 0.0);
    put(c, "model_file", std::string(""));
    put(c, "random.seed", static_cast<std::int64_t>(seeds.explorer()));
    put(c, "ddc.seed", static_cast<std::int64_t>(seeds.optimizer()));
    put(c, "schedule.seed", static_cast<std::int64_t>(seeds.schedule()));
    put(c, "schedule.budget_s", v.config.exploration_duration_s);
    put(c, "schedule.release_at_rest", v.config.exploration_release_at_rest);
    put(c, "schedule.level_start_deg_per_kmh", v.config.exploration_level_start_deg_per_kmh);
    stack_.reconfigure(o_.controller, c);
    const ExperimentConfig& x = v.config;
    stack_.reconfigure(o_.trainer, {{"past_commands", std::int64_t{x.past_commands}},
                                    {"past_speeds", std::int64_t{x.past_speeds}},
                                    {"delta_output", x.delta_output},
                                    {"ensemble_members", std::int64_t{x.ensemble_members}},
                                    {"horizon", std::int64_t{x.horizon}}});
  }

  /// Records the exploration of @p v and returns its session directory.
  std::string explore(const Variant& v, const Seeds& seeds) {
    const auto wall = SteadyClock::now();
    const ExperimentConfig& x = v.config;
    const std::string session = stack_.record(o_.recorder, "start");
    const double t0 = fresh_plant(seeds.exploration_plant());
    if (x.exploration_mode == "scheduled") {
      stack_.set_parameters(o_.controller, {{"mode", std::string("scheduled")}});
    } else {
      stack_.set_parameters(o_.controller, {{"target_kmh", x.exploration_target_kmh}, {"mode", std::string("random")}});
    }
    stack_.clear_faults(o_.controller);
    stack_.trigger(o_.controller + "/rearm");
    stack_.wait_sim_time(t0 + x.exploration_duration_s, o_.timeout);
    const std::string armed = stack_.diagnostic_value(o_.controller, "armed");
    stack_.set_parameters(o_.controller, {{"mode", std::string("idle")}});
    stack_.record(o_.recorder, "stop");
    // A released exploration records a car at rest: the model learns nothing. Say so.
    std::string problem;
    for (const std::string& f : stack_.faults(o_.controller)) problem += (problem.empty() ? "" : "; ") + f;
    if (!problem.empty() || armed == "false") {
      problem = "controller released the pedal (" + (problem.empty() ? "disarmed" : problem) + "): " +
                stack_.diagnostic_value(o_.controller, "message");
    }
    const experiment::Episode e = episode_from(stack_, t0, x.exploration_duration_s);
    experiment::write_frames(dir() + (v.name == "paper" ? "exploration_frames.csv" : "exploration_" + v.name + "_frames.csv"), e);
    double lo = 0, hi = 0;
    if (!e.frame_speed_kmh.empty()) {
      const auto [a, b] = std::minmax_element(e.frame_speed_kmh.begin(), e.frame_speed_kmh.end());
      lo = *a;
      hi = *b;
    }
    say("explore (" + v.name + "): " + fixed(x.exploration_duration_s, 1) + " s of sim time, mode " +
        x.exploration_mode + ", speed " + fixed(lo, 2) + " .. " + fixed(hi, 2) + " km/h, " +
        std::to_string(e.rows.size()) + " ticks, in " + fixed(wall_since(wall), 1) + " s wall -> " + session +
        (problem.empty() ? "" : "; STACK PROBLEM: " + problem));
    return session;
  }

  /// Trains on @p session and waits until the controller has the new model.
  ModelInfo train(const Variant& v, const Seeds& seeds, const std::string& session) {
    const auto wall = SteadyClock::now();
    const std::uint32_t before = stack_.latest_model() ? stack_.latest_model()->version : 0;
    stack_.train(o_.trainer, session, seeds.training(), static_cast<std::uint32_t>(v.config.training_epochs));
    const auto deadline = SteadyClock::now() + o_.timeout;
    std::optional<ModelInfo> model;
    while (!(model = stack_.latest_model()) || model->version <= before) {
      if (SteadyClock::now() > deadline) {
        throw StackError(o_.trainer + ": no new trainer/model within " + std::to_string(o_.timeout.count()) +
                         " s (trainer says: " + stack_.diagnostic_value(o_.trainer, "message") + ")");
      }
      std::this_thread::sleep_for(20ms);
    }
    const std::string version = "version " + std::to_string(model->version);
    while (stack_.diagnostic_value(o_.controller, "model").find(version) == std::string::npos) {
      if (SteadyClock::now() > deadline) {
        throw StackError(o_.controller + ": did not take trainer/model " + version + " within " +
                         std::to_string(o_.timeout.count()) + " s (model: " +
                         stack_.diagnostic_value(o_.controller, "model") + ")");
      }
      std::this_thread::sleep_for(20ms);
    }
    say("train (" + v.name + "): trainer/model " + version + ", test loss " + fixed(model->test_loss, 4) +
        ", in " + fixed(wall_since(wall), 1) + " s wall; the controller has it");
    return *model;
  }

  /// One evaluation run from rest: the row (its frames written).
  StackRow run(const std::string& row, const std::string& mode, double target_kmh, std::uint64_t plant_seed,
               double duration_s, const std::vector<double>& bands, double control_period_s) {
    const auto wall = SteadyClock::now();
    stack_.set_parameters(o_.controller, {{"target_kmh", target_kmh}, {"mode", mode}});
    const double t0 = fresh_plant(plant_seed);
    stack_.clear_faults(o_.controller);
    stack_.trigger(o_.controller + "/rearm");
    stack_.wait_sim_time(t0 + duration_s, o_.timeout);
    const std::string armed = stack_.diagnostic_value(o_.controller, "armed");
    stack_.set_parameters(o_.controller, {{"mode", std::string("idle")}});
    const experiment::Episode e = episode_from(stack_, t0, duration_s);
    if (e.frame_time_s.size() < 2) {
      throw StackError("run " + row + " at " + fixed(target_kmh, 1) + " km/h: no vehicle/state samples received");
    }
    experiment::write_frames(dir() + experiment::run_name(row, target_kmh) + "_frames.csv", e);
    StackRow r{experiment::compute_metrics(e, row, target_kmh, bands), std::nullopt, 0.0, "", 0.0};
    const std::vector<Tick> ticks = stack_.ticks(t0, t0 + duration_s);
    for (const Tick& t : ticks) r.mean_solve_time_us += t.solve_time_us;
    if (!ticks.empty()) r.mean_solve_time_us /= static_cast<double>(ticks.size());
    const std::string achieved = stack_.diagnostic_value(o_.plant_sim, "achieved_real_time_factor");
    if (!achieved.empty()) r.achieved_real_time_factor = std::stod(achieved);

    // A run the stack spoiled measures the stack, not the method: say so beside the row.
    const auto expected = static_cast<std::size_t>(std::floor(duration_s / control_period_s));
    std::string problem;
    for (const std::string& f : stack_.faults(o_.controller)) problem += (problem.empty() ? "" : "; ") + f;
    if (!problem.empty() || armed == "false") problem = "controller released the pedal (" + (problem.empty() ? "disarmed" : problem) + ")";
    if (ticks.size() * 10 < expected * 9) {
      problem += (problem.empty() ? "" : "; ") + std::to_string(ticks.size()) + " of " + std::to_string(expected) +
                 " control ticks (the stack did not keep up)";
    }
    r.stack_problem = problem;
    std::string line = row + " at " + fixed(target_kmh, 1) + " km/h:";
    for (std::size_t b = 0; b < bands.size(); ++b) {
      line += " T_conv(" + std::to_string(std::lround(bands[b] * 100)) + "%) " +
              (r.stack.t_conv_s[b] ? fixed(*r.stack.t_conv_s[b], 2) + " s" : std::string("never"));
    }
    line += ", overshoot " + fixed(r.stack.overshoot_pct, 1) + " %, " + std::to_string(ticks.size()) + " ticks, in " +
            fixed(wall_since(wall), 1) + " s wall (real-time factor " + fixed(r.achieved_real_time_factor, 1) + ")";
    if (!problem.empty()) line += "; STACK PROBLEM: " + problem;
    say(line);
    return r;
  }

  std::string dir() const { return o_.out_dir + "/"; }
  void say(const std::string& line) const {
    if (progress_) progress_("stack: " + line);
  }

 private:
  const StackProtocolOptions& o_;
  const Progress& progress_;
  StackClient& stack_;
};

bool wants(const std::vector<std::string>& list, const std::string& name) {
  return std::find(list.begin(), list.end(), name) != list.end();
}

}  // namespace

StackResult run_stack_experiment(const StackProtocolOptions& options, const Progress& progress) {
  const auto start = SteadyClock::now();
  for (const std::string& c : options.controllers) {
    if (c != "pid1" && c != "pid2" && c != "ddc" && c != "ddc_best") {
      throw std::invalid_argument("controller '" + c + "': must be one of pid1, pid2, ddc, ddc_best");
    }
  }
  std::filesystem::create_directories(options.out_dir);

  // The protocol: experiment.yaml (+ each variant's overlay) with the command line's changes.
  const auto load = [&](const std::string& overlay) {
    ExperimentConfig c = experiment::load_experiment_config(options.experiment_path, {overlay});
    if (options.seed) c.seed = *options.seed;
    if (options.exploration_s) c.exploration_duration_s = *options.exploration_s;
    if (options.run_s) c.run_duration_s = *options.run_s;
    if (!options.targets_kmh.empty()) c.targets_kmh = options.targets_kmh;
    return c;
  };
  std::vector<Variant> variants;
  const bool classic = wants(options.controllers, "pid1") || wants(options.controllers, "pid2") ||
                       wants(options.controllers, "ddc");
  if (classic) variants.push_back(Variant{"paper", load(options.paper_path), options.paper_path});
  if (wants(options.controllers, "ddc_best")) {
    variants.push_back(Variant{"best", load(options.best_path), options.best_path});
  }
  const ExperimentConfig& base = variants.front().config;

  core::ContextOptions context_options;
  context_options.name = "ddc_stack_experiment";
  auto context = core::Context::create(context_options);
  StackClient stack(context, options.nodes, std::chrono::duration_cast<std::chrono::nanoseconds>(options.timeout));
  Protocol protocol(options, progress, stack);
  protocol.say("waiting for " + std::to_string(options.nodes.size()) + " nodes to be active on ROS_DOMAIN_ID " +
               std::to_string(context->domain_id()));
  stack.wait_all_active(options.timeout);
  protocol.say("all active; seed " + std::to_string(base.seed) + ", exploration " +
               fixed(base.exploration_duration_s, 0) + " s, runs " + fixed(base.run_duration_s, 0) + " s");

  const double control_period_s = 1.0 / std::get<double>(stack.get_parameter(options.controller, "control_rate_hz"));
  StackResult result;
  result.table.band_fractions = base.bands;
  std::optional<ddcnet::TrainResult> training;
  for (const Variant& v : variants) {
    const Seeds seeds(v.config.seed);
    protocol.configure_for(v, seeds);
    const std::string session = protocol.explore(v, seeds);
    const ModelInfo model = protocol.train(v, seeds, session);
    if (!training) {
      ddcnet::Ensemble e = ddcnet::deserialize_ensemble(model.bytes, "trainer/model");
      training.emplace(ddcnet::TrainResult{e.members().front(), {}, 0, model.test_loss, 0, 0});
    }
    for (std::size_t i = 0; i < v.config.targets_kmh.size(); ++i) {
      const double target = v.config.targets_kmh[i];
      for (const std::string& c : options.controllers) {
        if (!v.owns(c)) continue;
        const std::string mode = c == "ddc_best" ? "ddc" : c;
        StackRow row = protocol.run(c, mode, target, seeds.evaluation_plant(i), v.config.run_duration_s,
                                    v.config.bands, control_period_s);
        result.table.runs.push_back(row.stack);
        result.rows.push_back(std::move(row));
      }
    }
  }

  // The in-process experiment for the same seeds, beside each row.
  if (options.in_process) {
    const auto wall = SteadyClock::now();
    for (const Variant& v : variants) {
      experiment::CliOptions cli;
      cli.plant_path = options.plant_path;
      cli.config_path = options.experiment_path;
      cli.controller_path = options.controller_path;
      cli.table_path = options.table_path;
      cli.overlays = {v.overlay_path};
      experiment::ExperimentSetup setup = experiment::load_setup(cli);
      setup.experiment = v.config;
      const std::string out = protocol.dir() + "in_process/" + v.name;
      std::filesystem::create_directories(out);
      const experiment::ExperimentResult reference = experiment::run_experiment(setup, out);
      for (StackRow& row : result.rows) {
        if (!v.owns(row.stack.controller)) continue;
        const std::string name = row.stack.controller == "ddc_best" ? "ddc" : row.stack.controller;
        for (const experiment::RunRecord& r : reference.runs) {
          if (r.metrics.controller == name && r.metrics.target_kmh == row.stack.target_kmh) row.in_process = r.metrics;
        }
      }
    }
    protocol.say("in-process reference (ddc_experiment, same seeds) in " + fixed(wall_since(wall), 1) + " s wall -> " +
                 protocol.dir() + "in_process/");
  }

  const std::string d = protocol.dir();
  experiment::write_file_atomically(d + "results.json", experiment::results_json(result.table));
  experiment::write_file_atomically(d + "results.csv", experiment::results_csv(result.table));
  result.wall_s = wall_since(start);
  experiment::write_file_atomically(d + "comparison.md", format_comparison(result));
  if (options.plots && training) {
    experiment::ExperimentResult plots{experiment::Episode{}, std::move(*training), {}, result.table};
    for (const StackRow& row : result.rows) {
      plots.runs.push_back(experiment::RunRecord{experiment::run_name(row.stack.controller, row.stack.target_kmh),
                                                 row.stack, experiment::Episode{}});
    }
    if (!experiment::write_plots(plots, base, options.out_dir)) protocol.say("gnuplot not installed: no plots");
  }
  return result;
}

std::size_t StackResult::problems() const {
  return static_cast<std::size_t>(
      std::count_if(rows.begin(), rows.end(), [](const StackRow& r) { return !r.stack_problem.empty(); }));
}

std::string format_comparison(const StackResult& result) {
  const std::vector<double>& bands = result.table.band_fractions;
  std::ostringstream s;
  s << "| controller | target [km/h] |";
  for (double b : bands) {
    const std::string p = std::to_string(std::lround(b * 100));
    s << " T" << p << " stack [s] | T" << p << " in-process [s] |";
  }
  s << " overshoot stack / in-process [%] | solve [µs] | real-time factor | stack problem |\n|---|---|";
  for (std::size_t b = 0; b < bands.size(); ++b) s << "---|---|";
  s << "---|---|---|---|\n";
  const auto t = [](const std::optional<double>& v) { return v ? fixed(*v, 2) : std::string("never"); };
  for (const StackRow& row : result.rows) {
    s << "| " << row.stack.controller << " | " << fixed(row.stack.target_kmh, 1) << " |";
    for (std::size_t b = 0; b < bands.size(); ++b) {
      s << " " << t(row.stack.t_conv_s[b]) << " | "
        << (row.in_process ? t(row.in_process->t_conv_s[b]) : std::string("-")) << " |";
    }
    s << " " << fixed(row.stack.overshoot_pct, 1) << " / "
      << (row.in_process ? fixed(row.in_process->overshoot_pct, 1) : std::string("-")) << " | "
      << (row.mean_solve_time_us > 0 ? fixed(row.mean_solve_time_us, 0) : std::string("-")) << " | "
      << fixed(row.achieved_real_time_factor, 1) << " | " << (row.stack_problem.empty() ? "none" : row.stack_problem)
      << " |\n";
  }
  return s.str();
}

}  // namespace ddc::stack_experiment
