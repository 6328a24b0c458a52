// Benchmarks of DDC-Net on one thread:
//   BM_ControlStep     one full control step (paper parameters, paper-shape trained model);
//                      counters p50_us / p99_us over every timed step
//   BM_ControlStepBest the step of config/ddc_best.yaml and more: state with the last 5
//                      commands and 5 speeds, delta outputs, the per-step offset estimate with
//                      its integral — plus an ensemble of 3 networks, which ddc_best does not
//                      use, as an upper bound (history, estimator and solve are all timed)
//   BM_Train           one full training run: 300 samples (270 windows), 100 epochs
//   BM_ForwardBackward one training-mode forward + backward (weights and inputs), batch 11
// plus the control network's own pass, for comparison.

#include <benchmark/benchmark.h>

#include "bench_step_times.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>
#include <vector>

#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/folded_network.hpp"
#include "ddc/ddcnet/offset_estimator.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/state_history.hpp"
#include "ddc/ddcnet/train.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kPaperRows = 300;
constexpr int kBatch = 11;  // N_batch + 1

// 60 s of the paper's Random rule on a first-order lag with dead time, as stream rows.
std::vector<StreamRow> random_rule_stream(int rows, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-1.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<StreamRow> stream;
  std::vector<double> commands;
  double v = 0, u = 0, prev_v = 0, prev_angle = 0;
  const double target = 10.0;
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    u = std::clamp(measured <= target ? u + step(rng) : u - step(rng), 0.0, 50.0);
    commands.push_back(u);
    const double angle = k == 0 ? 0.0 : commands[static_cast<std::size_t>(k - 1)];
    stream.push_back({0.2 * k, measured, k == 0 ? 0.0 : (measured - prev_v) / 0.2 / 3.6, angle,
                      k == 0 ? 0.0 : (angle - prev_angle) / 0.2, u, target});
    prev_v = measured;
    prev_angle = angle;
    const double delayed = k >= 2 ? commands[static_cast<std::size_t>(k - 2)] : 0.0;
    v += 0.2 * (0.4 * delayed - v);
  }
  return stream;
}

const Model& trained_model() {
  static const Model model =
      train(random_rule_stream(kPaperRows, 1), NetworkShape{}, TrainOptions{}).model;
  return model;
}

// Times `step` once per iteration: wall time, and this thread's CPU time per step (on a
// shared machine the wall p99 mostly measures preemption by other processes, the CPU p99 the
// code); reports their p50/p99 as counters.
template <typename Step>
void time_steps(benchmark::State& state, Step&& step) {
  bench::StepTimes times(1 << 20);
  for (auto _ : state) times.time(step);
  times.report(state);
}

void BM_ControlStep(benchmark::State& state) {
  DdcOptimizer optimizer(trained_model(), OptimizerParams{});
  const std::array<double, 4> measured = {6.0, 0.3, 14.0, 2.0};
  const double target = 10.0;
  optimizer.solve(measured, std::span(&target, 1));  // first step; the rest are warm
  time_steps(state, [&] {
    const auto solution = optimizer.solve(measured, std::span(&target, 1));
    benchmark::DoNotOptimize(solution.loss);
  });
}
BENCHMARK(BM_ControlStep)->Unit(benchmark::kMicrosecond);

NetworkShape best_shape() {
  NetworkShape shape;
  shape.state_layout = {5, 5};
  shape.state_dim = shape.state_layout.state_dim();
  shape.output_mode = OutputMode::kDelta;
  return shape;
}

const Ensemble& best_ensemble() {
  static const Ensemble ensemble =
      make_ensemble(train_ensemble(random_rule_stream(kPaperRows, 1), best_shape(), {}, 3));
  return ensemble;
}

void BM_ControlStepBest(benchmark::State& state) {
  OptimizerParams params;
  params.alpha = 100;
  DdcOptimizer optimizer(best_ensemble(), params);
  StateHistory history(best_shape().state_layout);
  OffsetParams offset;
  offset.per_step = true;
  offset.ki_per_s = 0.3;
  offset.integrate_within_fraction = 0.2;
  OffsetEstimator estimator(offset);
  StreamRow now{0.0, 6.0, 0.3, 14.0, 2.0, 0.0, 10.0};
  const double target = 10.0;
  const auto step = [&] {
    const std::span<const double> i_t = history.state(now);
    estimator.update(now.velocity_kmh, target, 0.2);
    const auto solution = optimizer.solve(i_t, std::span(&target, 1), estimator.offsets_kmh());
    estimator.record_prediction(solution.predicted_kmh);
    now.command_deg = solution.commands_deg[0];
    history.push(now);
    now.time_s += 0.2;
    benchmark::DoNotOptimize(solution.loss);
  };
  step();  // first step; the rest are warm
  time_steps(state, step);
}
BENCHMARK(BM_ControlStepBest)->Unit(benchmark::kMicrosecond);

void BM_Train(benchmark::State& state) {
  const std::vector<StreamRow> stream = random_rule_stream(kPaperRows, 2);
  for (auto _ : state) {
    const TrainResult result = train(stream, NetworkShape{}, TrainOptions{});
    benchmark::DoNotOptimize(result.best_test_loss);
  }
}
BENCHMARK(BM_Train)->Unit(benchmark::kMillisecond);

template <typename Scalar>
void forward_backward(benchmark::State& state) {
  using Net = Network<Scalar>;
  Net net(initial_params(NetworkShape{}, 3));
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  typename Net::Matrix x(net.input_size(), kBatch), dy(net.output_size(), kBatch);
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = static_cast<Scalar>(u(rng));
  for (Eigen::Index i = 0; i < dy.size(); ++i) dy(i) = static_cast<Scalar>(u(rng));
  for (auto _ : state) {
    benchmark::DoNotOptimize(net.forward(x, Mode::kTrain).data());
    net.backward(dy);
    benchmark::DoNotOptimize(net.input_gradient().data());
  }
}

void BM_ForwardBackward(benchmark::State& state) { forward_backward<float>(state); }
BENCHMARK(BM_ForwardBackward)->Unit(benchmark::kMicrosecond);

void BM_ForwardBackwardDouble(benchmark::State& state) { forward_backward<double>(state); }
BENCHMARK(BM_ForwardBackwardDouble)->Unit(benchmark::kMicrosecond);

// The control step's inner pass: folded network, forward + input gradient, batch 11.
template <typename Scalar>
void folded_forward_backward(benchmark::State& state) {
  using Net = FoldedNetwork<Scalar>;
  Net net(trained_model(), kBatch);
  typename Net::Matrix x = Net::Matrix::Constant(net.input_size(), kBatch, Scalar(10));
  typename Net::Matrix dy = Net::Matrix::Constant(net.output_size(), kBatch, Scalar(0.1));
  for (auto _ : state) {
    net.forward(x, kBatch);
    net.backward_input(dy, kBatch);
    benchmark::DoNotOptimize(net.input_gradient().data());
  }
}

void BM_FoldedForwardBackward(benchmark::State& state) { folded_forward_backward<float>(state); }
BENCHMARK(BM_FoldedForwardBackward)->Unit(benchmark::kMicrosecond);

void BM_FoldedForwardBackwardDouble(benchmark::State& state) {
  folded_forward_backward<double>(state);
}
BENCHMARK(BM_FoldedForwardBackwardDouble)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace ddc::ddcnet

BENCHMARK_MAIN();
