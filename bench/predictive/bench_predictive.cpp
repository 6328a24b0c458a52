// The SPC and DeePC control steps (issue 17) on one thread, to set beside bench_ddcnet's
// BM_ControlStep: N = 30 (the paper's horizon), T_ini = 5, 60 s of the paper's Random rule on
// a first-order lag with dead time (the same data generator as bench_ddcnet), box and rate
// limits on. Each timed step is one closed-loop tick on that lag: a new measured speed, the
// history pushed, the QP warm-started from the shifted plan and solved.
//   BM_SpcStep, BM_DeepcStep, BM_DeepcProjectionStep: counters p50_us / p99_us (wall) and
//   cpu_p50_us / cpu_p99_us (this thread's CPU time) over every timed step; qp_iterations
//   the mean ADMM iterations.
//   BM_DeepcBuild: building DeePC from the data (once per data set, not per tick).

#include <benchmark/benchmark.h>

#include "bench_step_times.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#include <vector>

#include "ddc/control/data_driven_predictive.hpp"
#include "ddc/control/predictive_controller.hpp"

namespace ddc::control {
namespace {

IoSeries random_rule_data(int rows, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-1.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  IoSeries s;
  double v = 0, u = 0;
  const double target = 10.0;
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    u = std::clamp(measured <= target ? u + step(rng) : u - step(rng), 0.0, 50.0);
    s.u.push_back(u);
    s.y.push_back(measured);
    const double delayed = k >= 2 ? s.u[static_cast<std::size_t>(k - 2)] : 0.0;
    v += 0.2 * (0.4 * delayed - v);
  }
  return s;
}

void time_closed_loop(benchmark::State& state, PredictiveController& controller) {
  bench::StepTimes times(1 << 20);
  std::vector<double> commands(3, 0.0);
  double v = 0, time_s = 0, iterations = 0, steps = 0;
  const double target = 10.0;
  std::normal_distribution<double> noise(0.0, 0.1);
  std::mt19937_64 rng(3);
  for (auto _ : state) {
    ControlContext ctx;
    ctx.time_s = time_s;
    ctx.state.speed_kmh = v + noise(rng);
    ctx.last_command_deg = commands.back();
    ctx.target_kmh = std::span<const double>(&target, 1);
    double u = 0;
    times.time([&] { u = controller.step(ctx); });
    iterations += controller.last_solution().qp.iterations;
    steps += 1;
    // The lag the data came from; every 200 ticks (40 s) the run starts again from rest.
    commands.push_back(u);
    v += 0.2 * (0.4 * commands[commands.size() - 3] - v);
    time_s += 0.2;
    if (static_cast<long>(steps) % 200 == 0) {
      controller.reset();
      v = 0;
      commands.assign(3, 0.0);
    }
  }
  times.report(state);
  state.counters["qp_iterations"] = iterations / std::max(1.0, steps);
}

PredictiveParams paper_horizon() {
  PredictiveParams p;  // N = 30, T_ini = 5, 60 deg/s rate limit, box 0..50 deg
  return p;
}

void BM_SpcStep(benchmark::State& state) {
  SpcParams params;
  params.mpc = paper_horizon();
  PredictiveController c("spc", fit_spc({random_rule_data(300, 1)}, params).problem, params.mpc);
  time_closed_loop(state, c);
}
BENCHMARK(BM_SpcStep)->Unit(benchmark::kMicrosecond);

void BM_DeepcStep(benchmark::State& state) {
  DeepcParams params;
  params.mpc = paper_horizon();
  PredictiveController c("deepc", fit_deepc({random_rule_data(300, 1)}, params).problem, params.mpc);
  time_closed_loop(state, c);
}
BENCHMARK(BM_DeepcStep)->Unit(benchmark::kMicrosecond);

void BM_DeepcProjectionStep(benchmark::State& state) {
  DeepcParams params;
  params.mpc = paper_horizon();
  params.regulariser = DeepcRegulariser::kProjection;
  PredictiveController c("deepc", fit_deepc({random_rule_data(300, 1)}, params).problem, params.mpc);
  time_closed_loop(state, c);
}
BENCHMARK(BM_DeepcProjectionStep)->Unit(benchmark::kMicrosecond);

void BM_DeepcBuild(benchmark::State& state) {
  const std::vector<IoSeries> data = {random_rule_data(300, 1)};
  DeepcParams params;
  params.mpc = paper_horizon();
  for (auto _ : state) benchmark::DoNotOptimize(fit_deepc(data, params).problem.P_u(0, 0));
}
BENCHMARK(BM_DeepcBuild)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ddc::control
BENCHMARK_MAIN();
