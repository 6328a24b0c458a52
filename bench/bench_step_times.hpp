#pragma once
/// @file Per-call timing of a control step for the step benchmarks (bench_ddcnet,
/// bench_robust, bench_predictive): wall time and this thread's CPU time of every call,
/// reported as p50 / p99 counters. CPU time separates the code's cost from preemption by other
/// processes on a loaded machine.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <ctime>
#include <vector>

namespace ddc::bench {

/// This thread's CPU time [µs].
inline double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

/// The @p p quantile of @p values (0 ≤ p ≤ 1; 1 = the maximum); @p values must not be empty.
inline double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size()));
  return values[std::min(values.size() - 1, index)];
}

/// Wall and CPU time of up to @p capacity calls (the first ones; no allocation while timing).
class StepTimes {
 public:
  explicit StepTimes(std::size_t capacity) {
    wall_us_.reserve(capacity);
    cpu_us_.reserve(capacity);
  }

  /// Calls @p step once and records its times.
  template <class Step>
  void time(Step&& step) {
    const double cpu_start = thread_cpu_us();
    const auto start = std::chrono::steady_clock::now();
    step();
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    const double cpu = thread_cpu_us() - cpu_start;
    if (wall_us_.size() < wall_us_.capacity()) {
      wall_us_.push_back(elapsed.count() * 1e6);
      cpu_us_.push_back(cpu);
    }
  }

  /// Counters p50_us / p99_us (wall) and cpu_p50_us / cpu_p99_us (this thread) on @p state.
  void report(benchmark::State& state) const {
    if (wall_us_.empty()) return;
    state.counters["p50_us"] = percentile(wall_us_, 0.50);
    state.counters["p99_us"] = percentile(wall_us_, 0.99);
    state.counters["cpu_p50_us"] = percentile(cpu_us_, 0.50);
    state.counters["cpu_p99_us"] = percentile(cpu_us_, 0.99);
  }
  double max_wall_us() const { return wall_us_.empty() ? 0.0 : percentile(wall_us_, 1.0); }

 private:
  std::vector<double> wall_us_, cpu_us_;
};

}  // namespace ddc::bench
