// Wall time of the simulated experiment (goal: the whole protocol in < 10 s).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "ddc/control/pid1.hpp"
#include "ddc/experiment/cli.hpp"
#include "ddc/experiment/protocol.hpp"

namespace {

namespace exp = ddc::experiment;

exp::ExperimentSetup nominal_setup() {
  return exp::load_setup(exp::parse_cli({}, DDC_CONFIG_DIR));
}

std::string scratch_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "ddc_bench_experiment";
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// Exploration, training (100 epochs), PID1/PID2/DDC at 5 and 10 km/h, all outputs but plots.
void BM_WholeProtocol(benchmark::State& state) {
  const exp::ExperimentSetup setup = nominal_setup();
  const std::string dir = scratch_dir();
  for (auto _ : state) {
    exp::ExperimentResult result = exp::run_experiment(setup, dir);
    benchmark::DoNotOptimize(result.table.runs.data());
  }
}
BENCHMARK(BM_WholeProtocol)->Unit(benchmark::kMillisecond)->Iterations(3);

/// One 40 s PID1 run: 40 000 plant steps and 200 control ticks — the unit of tune-pid's cost.
void BM_Pid1Episode40s(benchmark::State& state) {
  const exp::ExperimentSetup setup = nominal_setup();
  const auto mapper = setup.mapper();
  ddc::control::Pid1 pid(setup.controller.pid1);
  for (auto _ : state) {
    ddc::plant::Plant plant = exp::make_plant(setup, 1);
    exp::Episode episode =
        exp::run_episode(plant, pid, mapper, exp::make_spec(setup, 40.0, 10.0));
    benchmark::DoNotOptimize(episode.rows.data());
  }
}
BENCHMARK(BM_Pid1Episode40s)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
