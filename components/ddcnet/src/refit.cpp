#include "ddc/ddcnet/refit.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace ddc::ddcnet {
namespace {

// Tolerance of the window's time comparison: rows sit on a 0.2 s grid summed in floating point.
constexpr double kTimeEpsilonS = 1e-9;

void validate(const RefitOptions& o) {
  const auto bad = [](const std::string& what) { throw TrainError("refit: " + what); };
  if (!(o.window_s > 0) || !std::isfinite(o.window_s))
    bad("window_s = " + std::to_string(o.window_s) + ": must be > 0");
  if (!(o.holdout_fraction > 0 && o.holdout_fraction < 1))
    bad("holdout_fraction = " + std::to_string(o.holdout_fraction) + ": must be in (0, 1)");
  if (!(o.margin >= 0 && o.margin < 1))
    bad("margin = " + std::to_string(o.margin) + ": must be in [0, 1)");
  if (o.min_holdout_windows < 1)
    bad("min_holdout_windows = " + std::to_string(o.min_holdout_windows) + ": must be >= 1");
  if (o.min_train_windows < 1)
    bad("min_train_windows = " + std::to_string(o.min_train_windows) + ": must be >= 1");
  if (!(o.max_gap_s > 0) || !std::isfinite(o.max_gap_s))
    bad("max_gap_s = " + std::to_string(o.max_gap_s) + ": must be > 0");
}

/// Index of the first row of the recent window: newer than window_s before the last row and
/// after the last gap longer than max_gap_s.
std::size_t window_start(std::span<const StreamRow> rows, const RefitOptions& o) {
  if (rows.empty()) return 0;
  const double newest = rows.back().time_s;
  std::size_t first = rows.size() - 1;
  while (first > 0) {
    const StreamRow& before = rows[first - 1];
    if (newest - before.time_s >= o.window_s - kTimeEpsilonS) break;
    if (rows[first].time_s - before.time_s > o.max_gap_s) break;
    --first;
  }
  return first;
}

/// Windows a stream of `rows` rows gives for `shape` (0 when too short for one).
int window_count(int rows, const NetworkShape& shape) {
  return std::max(0, rows - shape.horizon - shape.state_layout.history_ticks());
}

std::string format(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

}  // namespace

const char* to_string(RefitOutcome outcome) {
  switch (outcome) {
    case RefitOutcome::kTooLittleData: return "too_little_data";
    case RefitOutcome::kRejected: return "rejected";
    case RefitOutcome::kAccepted: return "accepted";
  }
  return "unknown";
}

double prediction_mse_kmh2(const Model& model, const Windows& windows) {
  if (windows.inputs.cols() == 0) throw TrainError("prediction_mse_kmh2: no windows");
  const Eigen::MatrixXd predicted = model.predict(windows.inputs);
  if (predicted.rows() != windows.targets.rows() || predicted.cols() != windows.targets.cols()) {
    throw TrainError("prediction_mse_kmh2: the model predicts " + std::to_string(predicted.rows()) +
                     " values per window, the windows hold " + std::to_string(windows.targets.rows()));
  }
  return (predicted - windows.targets).squaredNorm() / static_cast<double>(predicted.size());
}

RefitResult refit(const std::vector<StreamRow>& exploration, std::span<const StreamRow> closed_loop,
                  const Model& current, const RefitOptions& options,
                  const std::function<void(const EpochReport&)>& progress) {
  validate(options);
  const NetworkShape& shape = current.shape();
  RefitResult result;

  // 1. The recent rows and their split: older part → training, newest part → holdout.
  const std::span<const StreamRow> recent = closed_loop.subspan(window_start(closed_loop, options));
  const auto rows = static_cast<int>(recent.size());
  const int holdout_rows = static_cast<int>(std::ceil(options.holdout_fraction * rows));
  const int train_rows = rows - holdout_rows;
  result.recent_rows = rows;
  result.holdout_rows = holdout_rows;
  result.holdout_windows = window_count(holdout_rows, shape);
  result.recent_train_windows = window_count(train_rows, shape);
  if (result.holdout_windows < options.min_holdout_windows ||
      result.recent_train_windows < options.min_train_windows) {
    result.reason = std::to_string(rows) + " recent rows give " +
                    std::to_string(result.recent_train_windows) + " training and " +
                    std::to_string(result.holdout_windows) + " holdout windows; need " +
                    std::to_string(options.min_train_windows) + " and " +
                    std::to_string(options.min_holdout_windows);
    return result;
  }
  const std::vector<StreamRow> train_part(recent.begin(), recent.begin() + train_rows);
  const std::vector<StreamRow> holdout_part(recent.begin() + train_rows, recent.end());
  const Windows holdout = make_windows(holdout_part, shape);
  const Windows recent_windows = make_windows(train_part, shape);
  const Windows explore_windows = make_windows(exploration, shape);
  result.exploration_windows = static_cast<int>(explore_windows.inputs.cols());

  // 2. The candidate: recent training windows first, exploration after, so train()'s test
  // tail is exactly the newest test_fraction of the exploration windows.
  const Eigen::Index n_recent = recent_windows.inputs.cols();
  const Eigen::Index n_explore = explore_windows.inputs.cols();
  const Eigen::Index total = n_recent + n_explore;
  Windows combined{Eigen::MatrixXd(shape.input_size(), total),
                   Eigen::MatrixXd(shape.output_size(), total)};
  combined.inputs << recent_windows.inputs, explore_windows.inputs;
  combined.targets << recent_windows.targets, explore_windows.targets;
  TrainOptions training = options.training;
  const double explore_test = std::max(
      1.0, static_cast<double>(std::lround(static_cast<double>(n_explore) * training.test_fraction)));
  training.test_fraction = explore_test / static_cast<double>(total);
  TrainResult trained = train(combined, shape, training, progress);
  result.candidate_best_epoch = trained.best_epoch;

  // 3. Both models on the same holdout.
  result.current_loss_kmh2 = prediction_mse_kmh2(current, holdout);
  result.candidate_loss_kmh2 = prediction_mse_kmh2(trained.model, holdout);
  const bool better = result.candidate_loss_kmh2 < (1.0 - options.margin) * result.current_loss_kmh2;
  result.outcome = better ? RefitOutcome::kAccepted : RefitOutcome::kRejected;
  result.reason = std::string(better ? "accepted" : "rejected") + ": holdout MSE candidate " +
                  format(result.candidate_loss_kmh2) + " vs current " +
                  format(result.current_loss_kmh2) + " (km/h)^2 on " +
                  std::to_string(result.holdout_windows) + " windows; candidate trained on " +
                  std::to_string(n_recent) + " recent + " + std::to_string(n_explore) +
                  " exploration windows";
  result.candidate = std::move(trained.model);
  return result;
}

}  // namespace ddc::ddcnet
