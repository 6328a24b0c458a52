#pragma once
/// @file An ensemble of DDC-Nets trained with different seeds (PETS style, Chua et al. 2018):
/// the optimizer uses the members' mean prediction and the gradient of that mean (= the mean
/// of the members' gradients), which averages out each member's own errors where data is
/// thin. One member is the paper's single model.

#include <Eigen/Core>
#include <functional>
#include <span>
#include <vector>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/ddcnet/train.hpp"

namespace ddc::ddcnet {

class Ensemble {
 public:
  /// Throws ModelError if `members` is empty or their shapes differ (naming the member).
  explicit Ensemble(std::vector<Model> members);
  /// A one-member ensemble: the model itself.
  explicit Ensemble(Model model);

  const std::vector<Model>& members() const { return members_; }
  int size() const { return static_cast<int>(members_.size()); }
  const NetworkShape& shape() const { return members_.front().shape(); }

  /// Mean of the members' Model::predict (inputs: input_size × m → output_size × m, km/h).
  Eigen::MatrixXd predict(const Eigen::MatrixXd& inputs) const;
  /// One window, as Model::predict.
  std::vector<double> predict(std::span<const double> state,
                              std::span<const double> commands_deg) const;

 private:
  std::vector<Model> members_;
};

/// Trains `members` models on the same stream with seeds options.seed, options.seed + 1, …
/// (each member's metadata keeps its own seed). Throws TrainError if members < 1.
std::vector<TrainResult> train_ensemble(
    const std::vector<StreamRow>& stream, const NetworkShape& shape, const TrainOptions& options,
    int members, const std::function<void(int member, const EpochReport&)>& progress = {});

/// The models of train_ensemble's results.
Ensemble make_ensemble(const std::vector<TrainResult>& results);

}  // namespace ddc::ddcnet
