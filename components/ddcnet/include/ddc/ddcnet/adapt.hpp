#pragma once
/// @file Fast online adaptation (beyond the paper, issue 12 item 4): a few bounded gradient
/// steps from the model in use on the newest closed-loop rows, kept only if the adapted model
/// predicts newer held-out rows better than the model in use.
///
/// Windows of the newest rows have a future that is partly still unknown: a window at tick t
/// needs u_{t+1..t+N} and s_{t+1..t+N}, and only the rows up to the newest one exist. So the
/// windows here are *masked*: their commands past the newest row hold the newest command sent
/// (what a zero-order hold would send; the mask removes every step whose speed is not known
/// yet, and the network's step k depends mostly on the commands up to k), and each target
/// step counts only if its row exists and lies before the window set's target limit. This lets
/// an update use the last few seconds instead of waiting for N = 30 future ticks (6 s).
///
/// Held-out rows: the newest holdout rows give the validation windows (targets in them only);
/// the training windows' targets stop before them, so no held-out speed is ever trained on.
///
/// DDS-free and deterministic (no random numbers).

#include <Eigen/Core>
#include <span>
#include <string>

#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::ddcnet {

/// Windows whose targets may be partly unknown (mask 0).
struct MaskedWindows {
  Eigen::MatrixXd inputs;   ///< input_size × m, physical units (as Windows)
  Eigen::MatrixXd targets;  ///< output_size × m [km/h]; 0 where mask is 0
  Eigen::MatrixXd mask;     ///< output_size × m, 1 = the target is known and counts
  int windows() const { return static_cast<int>(inputs.cols()); }
  double known() const { return mask.sum(); }
};

/// Masked windows at ticks t in [first_t, end_t) of @p rows (consecutive rows at the control
/// period, time order): the state and history as make_windows builds them (t ≥ max(K, M)), the
/// commands of rows t … t+N−1 (past the newest row: the newest row's command), the target of
/// step k = the speed of row t+k+1 when t+k+1 < target_limit (≤ rows.size()). A window with
/// fewer than @p min_known known steps is left out. Needs command_dim = output_dim = 1 and
/// state_dim = 4 + K + M; throws TrainError otherwise.
MaskedWindows make_masked_windows(std::span<const StreamRow> rows, const NetworkShape& shape, int first_t,
                                  int end_t, int target_limit, int min_known);

/// Mean squared error of @p model's predictions on the known targets [(km/h)²]; NaN without any.
double masked_mse_kmh2(const Ensemble& model, const MaskedWindows& windows);

struct AdaptOptions {
  /// Gradient steps per update, from the current weights (≥ 1).
  int steps = 5;
  /// Step size of plain gradient descent on the masked MSE in standardized output units (> 0).
  double learning_rate = 0.1;
  /// Bound on each step: the change of one member's parameters has L2 norm ≤ this (> 0). Few
  /// small steps from the current weights cannot move far from what 60 s of data taught. A
  /// step that does not lower the training loss is halved (up to 4 times), else the member's
  /// update stops there.
  double max_step_norm = 0.1;
  /// Accept when candidate_mse < (1 − margin) · current_mse, on the held-out windows ([0, 1)).
  double margin = 0.0;
  /// Throws TrainError "adapt.<name> = <value>: must be …".
  void validate() const;
};

struct AdaptResult {
  bool accepted = false;
  Ensemble model;              ///< the adapted model (accepted) or the current one (rejected)
  double current_mse_kmh2 = 0;   ///< on the held-out windows
  double candidate_mse_kmh2 = 0;
  double train_mse_before_kmh2 = 0, train_mse_after_kmh2 = 0;  ///< on the training windows
  std::string reason;            ///< one line: why, with the losses
};

/// One update: options.steps bounded gradient steps of every member (batch norm frozen at its
/// running statistics; a structured model's ARX part fixed, the members trained on what it
/// leaves) on @p train, then the held-out comparison on @p holdout. Throws TrainError if a
/// window set is empty or does not fit the model, or for bad options.
AdaptResult adapt(const Ensemble& current, const MaskedWindows& train, const MaskedWindows& holdout,
                  const AdaptOptions& options);

}  // namespace ddc::ddcnet
