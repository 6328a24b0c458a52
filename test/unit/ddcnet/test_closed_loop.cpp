// End to end: train on data from the synthetic lag plant, then let the optimizer drive it.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kTrainingRows = 1000;  // 200 s of random commands
constexpr int kTicks = 150;          // 30 s of control at 5 Hz
constexpr int kSettledFrom = 100;    // judge the last 10 s
constexpr double kTargetKmh = 10.0;

// Over training seeds 42–46 the RMS error in the last 10 s was 0.06–0.38 km/h. We demand it
// stays inside the paper's 10 % band at 10 km/h (1 km/h): a model or optimizer that does not
// work leaves the car at standstill (10 km/h error) or oscillating across the band.
TEST(ClosedLoop, DrivesTheSyntheticPlantToTheTarget) {
  const test::LagPlant plant{};
  const TrainResult trained =
      train(test::synthetic_stream(kTrainingRows, 42, plant), NetworkShape{}, TrainOptions{});
  DdcOptimizer optimizer(trained.model, OptimizerParams{});

  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, plant.noise_kmh);
  std::vector<double> sent(kTicks, 0.0);
  double v = 0, prev_measured = 0, prev_angle = 0, angle = 0, squared_error = 0;
  for (int k = 0; k < kTicks; ++k) {
    const double measured = v + noise(rng);
    const std::array<double, 4> state = {
        measured, k == 0 ? 0.0 : (measured - prev_measured) / test::kTickS / 3.6, angle,
        k == 0 ? 0.0 : (angle - prev_angle) / test::kTickS};
    const double u = optimizer.solve(state, std::span(&kTargetKmh, 1)).commands_deg[0];
    sent[static_cast<std::size_t>(k)] = u;
    prev_measured = measured;
    prev_angle = angle;
    angle = u;  // the ankle reaches the command by the next tick, as in the training data
    const int delayed = k - plant.delay_ticks;
    const double u_eff = delayed >= 0 ? sent[static_cast<std::size_t>(delayed)] : 0.0;
    v += test::kTickS / plant.tau_s * (plant.gain_kmh_per_deg * u_eff - v);
    if (k >= kSettledFrom) squared_error += (v - kTargetKmh) * (v - kTargetKmh);
  }
  const double rms = std::sqrt(squared_error / (kTicks - kSettledFrom));
  RecordProperty("rms_error_kmh", std::to_string(rms));
  EXPECT_LE(rms, 0.1 * kTargetKmh);
}

}  // namespace
}  // namespace ddc::ddcnet
