#pragma once
// A synthetic stream CSV: a first-order car (speed lags a pedal-driven target) under a random
// ankle command, at the 5 Hz control rate. Shared by the trainer unit and integration tests.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ddc/ddcnet/stream.hpp"

namespace ddc::trainer::test {

inline std::vector<ddcnet::StreamRow> synthetic_stream(int rows, unsigned seed = 7) {
  constexpr double kPeriodS = 0.2;
  constexpr double kTauS = 2.0;        // speed time constant
  constexpr double kGainKmhPerDeg = 0.4;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(-1.0, 2.0);
  std::vector<ddcnet::StreamRow> out;
  double v = 0, theta = 10, command = 10, prev_v = 0, prev_theta = 10;
  for (int k = 0; k < rows; ++k) {
    ddcnet::StreamRow r;
    r.time_s = k * kPeriodS;
    r.velocity_kmh = v;
    r.acceleration_mps2 = k == 0 ? 0 : (v - prev_v) / kPeriodS / 3.6;
    r.joint_angle_deg = theta;
    r.joint_velocity_dps = k == 0 ? 0 : (theta - prev_theta) / kPeriodS;
    command = std::clamp(command + (v <= 5 ? step(rng) : -step(rng)), 0.0, 50.0);
    r.command_deg = command;
    r.target_kmh = 5;
    out.push_back(r);
    prev_v = v;
    prev_theta = theta;
    theta += 0.5 * (command - theta);  // the ankle follows the command within a tick or two
    v += kPeriodS / kTauS * (kGainKmhPerDeg * std::max(theta - 8.0, 0.0) - v);
  }
  return out;
}

inline void write_stream(const std::string& path, const std::vector<ddcnet::StreamRow>& rows) {
  ddcnet::StreamCsvWriter writer(path);
  for (const auto& r : rows) writer.append(r);
}

}  // namespace ddc::trainer::test
