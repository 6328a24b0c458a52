#pragma once
/// @file Closed-loop refit (beyond the paper, issue 7 item 4): retrain DDC-Net on the
/// exploration stream plus the newest closed-loop rows, and keep the new model only if it
/// predicts the newest closed-loop data better than the model in use.
///
/// The decision is made on data neither model was trained on: the newest holdout_fraction of
/// the recent closed-loop rows. The candidate is trained on the exploration stream and the
/// older recent rows only; the current model (trained on exploration, or an earlier refit
/// whose recent rows all lie before this holdout — the holdout only moves forward in time)
/// has not seen them either. Losses of models trained on different data are only comparable
/// on such a common test set; each model's own early-stopping loss is not.
///
/// DDS-free and deterministic: same inputs and seed → the same candidate bit for bit.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/ddcnet/train.hpp"

namespace ddc::ddcnet {

struct RefitOptions {
  /// Training of the candidate: seed, epochs, batch size, learning rate, metadata. Its
  /// test_fraction is the early-stopping share of the *exploration* windows (the candidate
  /// stops early on the newest exploration windows, as the original training did); the
  /// closed-loop training windows are all trained on.
  TrainOptions training;
  /// Recent closed-loop rows: those less than window_s older than the newest row [s], > 0.
  double window_s = 30.0;
  /// Newest fraction of the recent rows held out to compare the two models, in (0, 1).
  double holdout_fraction = 0.3;
  /// Accept when candidate_loss < (1 − margin) · current_loss; in [0, 1). A relative margin,
  /// so the rule does not depend on the speed scale.
  double margin = 0.05;
  /// Fewer windows than this in the holdout (or among the recent training rows) → no refit.
  int min_holdout_windows = 5;
  int min_train_windows = 5;
  /// A gap between consecutive recent rows longer than this [s] starts a new segment; only
  /// the newest segment counts (a window must not span a pause of the recorder).
  double max_gap_s = 1.0;
};

enum class RefitOutcome {
  kTooLittleData,  ///< not enough recent rows for the holdout and training windows; no training
  kRejected,       ///< candidate trained, but not better than the current model by the margin
  kAccepted,       ///< candidate better on the holdout: use `candidate`
};

/// "too_little_data", "rejected", "accepted".
const char* to_string(RefitOutcome outcome);

struct RefitResult {
  RefitOutcome outcome = RefitOutcome::kTooLittleData;
  std::string reason;  ///< one line: why (counts, losses)
  /// The trained candidate (kRejected and kAccepted); its metadata.test_loss is its
  /// early-stopping loss (standardized units), as for any trained model.
  std::optional<Model> candidate;
  /// Mean squared error of each model's predicted speeds on the holdout windows [(km/h)²]
  /// (NaN for kTooLittleData).
  double current_loss_kmh2 = std::numeric_limits<double>::quiet_NaN();
  double candidate_loss_kmh2 = std::numeric_limits<double>::quiet_NaN();
  int recent_rows = 0;          ///< rows in the window (newest segment)
  int holdout_rows = 0;         ///< of those, the newest, held out
  int holdout_windows = 0;      ///< windows built from the holdout rows only
  int recent_train_windows = 0; ///< windows built from the older recent rows only
  int exploration_windows = 0;
  int candidate_best_epoch = 0;
};

/// Mean squared error of @p model's predicted speeds against the windows' targets, over every
/// window and horizon step [(km/h)²]. Windows must fit the model's shape.
double prediction_mse_kmh2(const Model& model, const Windows& windows);

/// One refit. @p exploration: the stream the current model was trained on (or any exploration
/// stream); @p closed_loop: the closed-loop stream so far, in time order (only its newest
/// window_s are used). The candidate has @p current's shape.
///
/// The recent rows are split at row index: the older part gives training windows, the newest
/// ceil(holdout_fraction · rows) give the holdout windows, so no holdout target is ever a
/// training target or input. Training windows: the recent ones first, then the exploration
/// ones, so train()'s test tail is the newest exploration windows.
/// @p progress gets each epoch of the candidate's training (it may throw to cancel; the
/// exception propagates). @throws TrainError for bad options, too short an exploration
/// stream or a diverged training.
RefitResult refit(const std::vector<StreamRow>& exploration, std::span<const StreamRow> closed_loop,
                  const Model& current, const RefitOptions& options,
                  const std::function<void(const EpochReport&)>& progress = {});

}  // namespace ddc::ddcnet
