// Benchmarks of issue 12's mechanisms on one thread (docs/results/robust_ddc.md):
//   BM_TrainBestEnsemble    the training of config/ddc_best.yaml: 3 networks (state with 5
//                           commands and 5 speeds, delta outputs), 300 rows, 100 epochs
//   BM_TrainStructured      the structured model: ARX fit + 3 networks on its residual
//   BM_AdaptUpdate          one online adaptation update (ddc.adapt defaults: 5 steps on the
//                           newest 12 s, validation on the newest 3 s) of the 3-network ensemble
//   BM_TrainActiveAcquisition  item 3's training cost: the ensemble of the first 40 s (200
//                           rows) that picks the dwells, then the final one on all 300 rows
//   BM_ActiveSwitch         the active part's one-off work at the switch (ActiveExplorer's
//                           first active step): the steady-state command and the spread of 16
//                           probe sequences at each of 10 candidate levels, with a given model
//   BM_DdcStep/<variant>    DdcController::step with config/ddc_best.yaml's parameters on a
//                           simulated lag plant; variant 0 = ddc_best, 1 = + online adaptation
//                           (every 5th step also runs an update), 2 = + trust gate; counters
//                           p50_us / p99_us (wall) and cpu_p50_us / cpu_p99_us (this thread)

#include <benchmark/benchmark.h>

#include "bench_step_times.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <vector>

#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/controller/controller_params.hpp"
#include "ddc/controller/ddc_controller.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/ddcnet/adapt.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/train.hpp"

namespace ddc {
namespace {

constexpr int kRows = 300;  // 60 s at 5 Hz: the exploration budget
constexpr double kPeriodS = 0.2;

/// A first-order lag (τ 1 s, 0.4 km/h per deg, 2 ticks dead time, 0.1 km/h noise).
class LagPlant {
 public:
  explicit LagPlant(std::uint64_t seed) : rng_(seed) {}
  control::ControlState state() { return {speed_ + noise_(rng_), accel_, ankle_, ankle_vel_}; }
  void step(double command_deg) {
    queue_.push_back(command_deg);
    const double applied = queue_.size() > 2 ? queue_[queue_.size() - 3] : 0.0;
    const double next = speed_ + kPeriodS * (0.4 * applied - speed_);
    accel_ = (next - speed_) / kPeriodS / 3.6;
    ankle_vel_ = (command_deg - ankle_) / kPeriodS;
    ankle_ = command_deg;
    speed_ = next;
    if (queue_.size() > 8) queue_.erase(queue_.begin());
  }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 0.1};
  double speed_ = 0, accel_ = 0, ankle_ = 0, ankle_vel_ = 0;
  std::vector<double> queue_;
};

std::vector<ddcnet::StreamRow> exploration(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-3.0, 3.0);
  LagPlant plant(seed + 1);
  std::vector<ddcnet::StreamRow> rows;
  double u = 10.0;
  for (int k = 0; k < kRows; ++k) {
    u = std::clamp(u + step(rng), 0.0, 50.0);
    const control::ControlState s = plant.state();
    rows.push_back({k * kPeriodS, s.speed_kmh, s.accel_mps2, s.ankle_deg, s.ankle_vel_dps, u, 10.0});
    plant.step(u);
  }
  return rows;
}

ddcnet::NetworkShape best_shape() {
  ddcnet::NetworkShape shape;  // the paper's horizon and hidden widths
  shape.state_layout = {5, 5};
  shape.state_dim = shape.state_layout.state_dim();
  shape.output_mode = ddcnet::OutputMode::kDelta;
  return shape;
}

const ddcnet::Ensemble& best_ensemble() {
  static const ddcnet::Ensemble ensemble =
      ddcnet::make_ensemble(ddcnet::train_ensemble(exploration(1), best_shape(), {}, 3));
  return ensemble;
}

void BM_TrainBestEnsemble(benchmark::State& state) {
  const std::vector<ddcnet::StreamRow> rows = exploration(2);
  for (auto _ : state) {
    const auto results = ddcnet::train_ensemble(rows, best_shape(), {}, 3);
    benchmark::DoNotOptimize(results.front().best_test_loss);
  }
}
BENCHMARK(BM_TrainBestEnsemble)->Unit(benchmark::kMillisecond);

void BM_TrainStructured(benchmark::State& state) {
  const std::vector<ddcnet::StreamRow> rows = exploration(2);
  ddcnet::ArxFitOptions arx;
  arx.ridge = 10.0;  // config/robust/arx.yaml
  for (auto _ : state) {
    const ddcnet::StructuredTraining t = ddcnet::train_structured_ensemble(rows, best_shape(), {}, 3, arx);
    benchmark::DoNotOptimize(t.members.front().best_test_loss);
  }
}
BENCHMARK(BM_TrainStructured)->Unit(benchmark::kMillisecond);

void BM_TrainActiveAcquisition(benchmark::State& state) {
  const std::vector<ddcnet::StreamRow> rows = exploration(2);
  const std::vector<ddcnet::StreamRow> first(rows.begin(), rows.begin() + kRows * 2 / 3);
  for (auto _ : state) {
    const auto model_of_first_part = ddcnet::train_ensemble(first, best_shape(), {}, 3);
    const auto final_model = ddcnet::train_ensemble(rows, best_shape(), {}, 3);
    benchmark::DoNotOptimize(model_of_first_part.front().best_test_loss);
    benchmark::DoNotOptimize(final_model.front().best_test_loss);
  }
}
BENCHMARK(BM_TrainActiveAcquisition)->Unit(benchmark::kMillisecond);

void BM_ActiveSwitch(benchmark::State& state) {
  controller::ActiveAcquisitionParams active;  // the defaults: 2 targets x 5 levels, 16 probes
  control::ScheduledExplorerParams scheduled;
  control::ControlContext ctx;
  const double target = 5.0;
  ctx.target_kmh = std::span<const double>(&target, 1);
  ctx.last_command_deg = 12.0;
  double t = 0;
  for (auto _ : state) {
    controller::ActiveExplorer explorer(scheduled, active, 20.0, best_ensemble(), /*skip_first_part=*/true);
    ctx.time_s = t;
    t += kPeriodS;
    benchmark::DoNotOptimize(explorer.step(ctx));  // the first step scores every candidate
  }
}
BENCHMARK(BM_ActiveSwitch)->Unit(benchmark::kMillisecond);

void BM_AdaptUpdate(benchmark::State& state) {
  const controller::AdaptParams a;  // the defaults of config/controller.yaml
  std::vector<ddcnet::StreamRow> rows = exploration(3);
  rows.resize(static_cast<std::size_t>(a.window_s / kPeriodS));
  const int n = static_cast<int>(rows.size());
  const int split = n - static_cast<int>(a.holdout_s / kPeriodS);
  const ddcnet::MaskedWindows train =
      ddcnet::make_masked_windows(rows, best_shape(), 0, split, split, a.min_known_steps);
  const ddcnet::MaskedWindows holdout = ddcnet::make_masked_windows(rows, best_shape(), split, n, n, a.min_known_steps);
  for (auto _ : state) {
    const ddcnet::AdaptResult r = ddcnet::adapt(best_ensemble(), train, holdout, a.options);
    benchmark::DoNotOptimize(r.candidate_mse_kmh2);
  }
}
BENCHMARK(BM_AdaptUpdate)->Unit(benchmark::kMillisecond);

controller::DdcParams best_params(int variant) {
  core::ParameterStore store("controller");
  controller::DdcParams p = controller::declare_controller_params(store).ddc;  // code defaults
  p.optimizer.alpha = 100;  // config/ddc_best.yaml
  p.offset_correction = true;
  p.offset.per_step = true;
  p.offset.ki_per_s = 0.3;
  p.offset.integrate_within_fraction = 0.2;
  if (variant == 1) p.adapt.enabled = true;
  if (variant == 2) p.trust.enabled = true;
  return p;
}

void BM_DdcStep(benchmark::State& state) {
  controller::DdcController ddc(best_ensemble(), best_params(static_cast<int>(state.range(0))));
  LagPlant plant(5);
  const double target = 10.0;
  double last = 0, time_s = 0;
  bench::StepTimes times(1 << 16);
  long steps = 0;
  for (auto _ : state) {
    // A fresh run every 30 s of controller time, as ddc_experiment's evaluation runs.
    if (steps % 150 == 0) {
      ddc.reset();
      plant = LagPlant(5);
      last = 0;
    }
    control::ControlContext ctx;
    ctx.time_s = time_s;
    ctx.state = plant.state();
    ctx.target_kmh = std::span(&target, 1);
    ctx.last_command_deg = last;
    times.time([&] { last = ddc.step(ctx); });
    plant.step(last);
    time_s += kPeriodS;
    ++steps;
  }
  times.report(state);
  state.counters["max_us"] = times.max_wall_us();
}
BENCHMARK(BM_DdcStep)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace ddc

BENCHMARK_MAIN();
