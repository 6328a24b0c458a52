// Plant::step() must not allocate: counts global operator new calls around a run of steps.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "ddc/plant/geometry.hpp"
#include "ddc/plant/plant.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Replacing the global allocation functions affects the whole test binary; they only count.
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace ddc::plant {
namespace {

TEST(PlantAllocation, StepDoesNotAllocate) {
  const PlantParams p = load_plant_params(std::string(DDC_CONFIG_DIR) + "/plant.yaml");
  Plant plant(p, 7);
  std::array<double, kMuscleCount> command{};
  for (int k = 0; k < kMuscleCount; ++k) {
    command[static_cast<std::size_t>(k)] = nominal_path_length_m(p, k, 30.0) - p.muscles.pretension[static_cast<std::size_t>(k)];
  }
  {  // the counter itself works (called through a volatile pointer so it cannot be elided)
    void* (*volatile allocate)(std::size_t) = &::operator new;
    const long start = g_allocations.load();
    ::operator delete(allocate(16));
    ASSERT_EQ(g_allocations.load() - start, 1);
  }
  const long before = g_allocations.load();
  plant.set_muscle_command(command);
  for (int i = 0; i < 20000; ++i) plant.step();  // presses the pedal, speed frames, delay line wraps
  plant.set_pedal_estop(true);
  for (int i = 0; i < 1000; ++i) plant.step();
  const long after = g_allocations.load();
  ASSERT_GT(plant.truth().speed_kmh, 1.0) << "the run exercised the drivetrain";
  EXPECT_EQ(after - before, 0);
}

}  // namespace
}  // namespace ddc::plant
