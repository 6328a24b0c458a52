// Plant step throughput. 1 step = sim.dt = 1 ms of simulated time, so the real-time factor is
// steps/s × dt (goal: ≥ 2,000× real time = 2,000,000 steps/s on one core).
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "ddc/plant/geometry.hpp"
#include "ddc/plant/plant.hpp"

namespace {

using ddc::plant::kMuscleCount;
using ddc::plant::Plant;
using ddc::plant::PlantParams;

PlantParams reference_params() {
  return ddc::plant::load_plant_params(std::string(DDC_CONFIG_DIR) + "/plant.yaml");
}

/// Steps the plant the way the experiment runner does: a new winch command from the adapter
/// every 10 steps (100 Hz), the ankle swinging through the pedal stroke.
void BM_PlantStepDriven(benchmark::State& state) {
  const PlantParams p = reference_params();
  Plant plant(p, 1);
  const int steps_per_command = static_cast<int>(std::lround(1.0 / (p.sim.adapter_rate_hz * p.sim.dt)));
  std::array<double, kMuscleCount> command{};
  long step = 0;
  for (auto _ : state) {
    if (step % steps_per_command == 0) {
      const double angle_deg = 24.0 + 14.0 * std::sin(1e-3 * static_cast<double>(step));
      for (int k = 0; k < kMuscleCount; ++k) {
        command[static_cast<std::size_t>(k)] = ddc::plant::nominal_path_length_m(p, k, angle_deg) -
                                               p.muscles.pretension[static_cast<std::size_t>(k)];
      }
      plant.set_muscle_command(command);
    }
    plant.step();
    ++step;
    benchmark::DoNotOptimize(plant.sensors());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * p.sim.dt, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlantStepDriven);

/// The plant holding still (no command changes): the floor of the per-step cost.
void BM_PlantStepIdle(benchmark::State& state) {
  const PlantParams p = reference_params();
  Plant plant(p, 1);
  for (auto _ : state) {
    plant.step();
    benchmark::DoNotOptimize(plant.sensors());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * p.sim.dt, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlantStepIdle);

}  // namespace

BENCHMARK_MAIN();
