#pragma once
// Helpers shared by the ddcnet tests: a known synthetic plant written as stream rows, small
// models with explicit weights, and temporary directories.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::ddcnet::test {

inline constexpr double kTickS = 0.2;  // t_interval of the stream

/// The trailer of the model and ensemble files: FNV-1a 64 of every byte before it.
inline constexpr std::size_t kChecksumBytes = 8;

/// A small shape for file tests: horizon 3, 2 state values, hidden {4, 3}.
inline NetworkShape tiny_shape() {
  NetworkShape shape;
  shape.horizon = 3;
  shape.state_dim = 2;
  shape.hidden = {4, 3};
  return shape;
}

/// Recomputes a model or ensemble file's checksum trailer after a test edited its bytes, so
/// the reader gets past the checksum to the check under test.
inline void rewrite_checksum(std::string& bytes) {
  const std::uint64_t sum = fnv1a64(std::string_view(bytes).substr(0, bytes.size() - kChecksumBytes));
  std::memcpy(bytes.data() + bytes.size() - kChecksumBytes, &sum, sizeof sum);
}

/// A first-order lag with dead time: v_{k+1} = v_k + (dt/τ)(gain·u_{k−delay} − v_k), the
/// measured speed adds white noise of `noise_kmh`. Commands follow a random walk with
/// occasional jumps in [0°, 50°], so the data covers the operating range.
struct LagPlant {
  double tau_s = 1.0;
  double gain_kmh_per_deg = 0.4;
  int delay_ticks = 2;
  double noise_kmh = 0.1;
};

inline std::vector<StreamRow> synthetic_stream(int rows, std::uint64_t seed,
                                               const LagPlant& plant = {}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-3.0, 3.0), jump(0.0, 50.0), coin(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, plant.noise_kmh);
  std::vector<double> commands(static_cast<std::size_t>(rows));
  double u = 20.0;
  for (double& c : commands) {
    u = coin(rng) < 0.05 ? jump(rng) : std::clamp(u + step(rng), 0.0, 50.0);
    c = u;
  }
  std::vector<StreamRow> stream;
  double v = 0.0, prev_measured = 0.0, prev_angle = 0.0;
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    // The ankle follows the previous command; the angle is a state input like on the robot.
    const double angle = k == 0 ? 0.0 : commands[static_cast<std::size_t>(k - 1)];
    StreamRow row;
    row.time_s = k * kTickS;
    row.velocity_kmh = measured;
    row.acceleration_mps2 = k == 0 ? 0.0 : (measured - prev_measured) / kTickS / 3.6;
    row.joint_angle_deg = angle;
    row.joint_velocity_dps = k == 0 ? 0.0 : (angle - prev_angle) / kTickS;
    row.command_deg = commands[static_cast<std::size_t>(k)];
    row.target_kmh = 10.0;
    stream.push_back(row);
    prev_measured = measured;
    prev_angle = angle;
    const int delayed = k - plant.delay_ticks;
    const double u_eff = delayed >= 0 ? commands[static_cast<std::size_t>(delayed)] : 0.0;
    v += kTickS / plant.tau_s * (plant.gain_kmh_per_deg * u_eff - v);
  }
  return stream;
}

/// Identity standardization for `shape` (raw units = network units).
inline Standardization identity_standardization(const NetworkShape& shape) {
  Standardization s;
  s.state_mean = Eigen::VectorXd::Zero(shape.state_dim);
  s.state_std = Eigen::VectorXd::Ones(shape.state_dim);
  return s;
}

/// A model without hidden layers: s_k = gain · u_k + offset (the state is ignored).
inline Model linear_model(int horizon, double gain, double offset) {
  NetworkShape shape;
  shape.horizon = horizon;
  shape.hidden = {};
  LayerParams layer;
  layer.weight = Eigen::MatrixXd::Zero(shape.output_size(), shape.input_size());
  for (int k = 0; k < horizon; ++k) layer.weight(k, shape.state_dim + k) = gain;
  layer.bias = Eigen::VectorXd::Constant(shape.output_size(), offset);
  return Model(shape, identity_standardization(shape), {layer});
}

/// A model with random parameters, random running statistics and random standardization.
inline Model random_model(const NetworkShape& shape, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), positive(0.5, 2.0);
  std::vector<LayerParams> layers = initial_params(shape, seed);
  for (LayerParams& layer : layers) {
    for (Eigen::Index i = 0; i < layer.bias.size(); ++i) layer.bias(i) = u(rng);
    for (Eigen::Index i = 0; i < layer.gamma.size(); ++i) {
      layer.gamma(i) = positive(rng);
      layer.running_mean(i) = 0.3 * u(rng);
      layer.running_var(i) = 0.2 * positive(rng);
    }
  }
  Standardization s;
  s.state_mean = Eigen::VectorXd::Zero(shape.state_dim);
  s.state_std = Eigen::VectorXd::Ones(shape.state_dim);
  for (int i = 0; i < shape.state_dim; ++i) {
    s.state_mean(i) = 5 * u(rng);
    s.state_std(i) = 3 * positive(rng);
  }
  s.command_mean = 20 + 5 * u(rng);
  s.command_std = 10 * positive(rng);
  s.output_mean = 8 + u(rng);
  s.output_std = 4 * positive(rng);
  TrainingMetadata meta;
  meta.dataset_id = "random:" + std::to_string(seed);
  meta.seed = seed;
  meta.epochs = 7;
  meta.best_epoch = 5;
  meta.test_loss = 0.125;
  meta.train_windows = 216;
  meta.test_windows = 54;
  meta.batch_size = 32;
  meta.learning_rate = 3e-3;
  meta.created_utc = "2026-12-12T10:00:00Z";
  return Model(shape, s, std::move(layers), meta);
}

/// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ddcnet_test_XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline void write_stream(const std::string& path, const std::vector<StreamRow>& rows) {
  StreamCsvWriter writer(path);
  for (const StreamRow& row : rows) writer.append(row);
}

}  // namespace ddc::ddcnet::test
