#pragma once
/// @file Training DDC-Net on a recorded stream (DESIGN §5): windows, held-out test split,
/// MSE, Adam, keep the parameters of the epoch with the lowest test loss.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::ddcnet {

/// Training windows in physical units, one per column.
/// Window t: inputs = [i_t = (velocity, acceleration, joint angle, joint velocity) of row t,
/// then (shape.state_layout) the command of rows t−1 … t−K and the velocity of rows
/// t−1 … t−M, then the command of rows t … t+N−1 (u_{t+1..t+N})]; targets = velocity of rows
/// t+1 … t+N, always absolute speeds (train() converts them for a delta model).
/// Windows start at t = max(K, M), so every history value is a recorded one: R rows give
/// R − N − max(K, M) windows (R − N for the paper's state), in time order.
struct Windows {
  Eigen::MatrixXd inputs;   ///< input_size × windows
  Eigen::MatrixXd targets;  ///< output_size × windows [km/h]
};

/// Builds the windows. Needs shape.state_dim = 4 + K + M, command_dim = 1, output_dim = 1
/// (what the stream holds) and at least max(K, M) + horizon + 1 rows; throws TrainError
/// otherwise.
Windows make_windows(const std::vector<StreamRow>& stream, const NetworkShape& shape);

struct TrainOptions {
  std::uint64_t seed = 1;  ///< initialization and shuffling
  int epochs = 100;
  /// Windows per Adam step; a last mini-batch of one is skipped. 32 and the step size below
  /// reached the lowest held-out loss in 100 epochs on the synthetic lag plant of the tests
  /// (against batch 8/16 and step 1e-3/1e-2); the paper gives neither.
  int batch_size = 32;
  double learning_rate = 3e-3;  ///< Adam step size (β1 = 0.9, β2 = 0.999, ε = 1e-8)
  /// Fraction of windows held out as the test set: the contiguous tail (the newest windows).
  /// Windows overlap by N − 1 rows, so a random split would put near-copies of every test
  /// window into the training set; the tail keeps the test loss an honest early-stopping signal.
  double test_fraction = 0.2;
  std::string dataset_id;   ///< copied into the model's metadata
  std::string created_utc;  ///< copied into the model's metadata (the core reads no clock)
};

/// Losses are mean squared errors in standardized output units (multiply by output_std² for
/// (km/h)²).
struct EpochReport {
  int epoch;          ///< 1-based
  double train_loss;  ///< mean over the epoch's mini-batches (training mode), sample-weighted
  double test_loss;   ///< evaluation mode on the test windows
  bool best;          ///< lowest test loss so far (the model keeps this epoch)
};

struct TrainResult {
  Model model;  ///< parameters of the best epoch
  std::vector<EpochReport> epochs;
  int best_epoch;
  double best_test_loss;
  int train_windows, test_windows;
};

/// Trains from scratch. Same stream, shape and options → the same model bit for bit (on one
/// machine and build). Throws TrainError on too few rows or bad options.
TrainResult train(const std::vector<StreamRow>& stream, const NetworkShape& shape,
                  const TrainOptions& options,
                  const std::function<void(const EpochReport&)>& progress = {});

/// Same, from windows already built (e.g. from another data source).
TrainResult train(const Windows& windows, const NetworkShape& shape, const TrainOptions& options,
                  const std::function<void(const EpochReport&)>& progress = {});

}  // namespace ddc::ddcnet
