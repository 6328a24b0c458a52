#include "ddc/ddcnet/ensemble.hpp"

#include <string>
#include <utility>

namespace ddc::ddcnet {

Ensemble::Ensemble(std::vector<Model> members) : members_(std::move(members)) {
  if (members_.empty()) throw ModelError("ensemble: needs at least one member, got 0");
  for (std::size_t i = 1; i < members_.size(); ++i) {
    if (!(members_[i].shape() == members_.front().shape())) {
      throw ModelError("ensemble: member " + std::to_string(i) +
                       " has another shape than member 0 (horizon, sizes, state layout and "
                       "output mode must all match)");
    }
  }
}

Ensemble::Ensemble(Model model) : members_{std::move(model)} {}

Eigen::MatrixXd Ensemble::predict(const Eigen::MatrixXd& inputs) const {
  Eigen::MatrixXd sum = members_.front().predict(inputs);
  for (std::size_t i = 1; i < members_.size(); ++i) sum += members_[i].predict(inputs);
  return sum / static_cast<double>(members_.size());
}

std::vector<double> Ensemble::predict(std::span<const double> state,
                                      std::span<const double> commands_deg) const {
  std::vector<double> mean = members_.front().predict(state, commands_deg);
  for (std::size_t i = 1; i < members_.size(); ++i) {
    const std::vector<double> member = members_[i].predict(state, commands_deg);
    for (std::size_t k = 0; k < mean.size(); ++k) mean[k] += member[k];
  }
  for (double& value : mean) value /= static_cast<double>(members_.size());
  return mean;
}

std::vector<TrainResult> train_ensemble(
    const std::vector<StreamRow>& stream, const NetworkShape& shape, const TrainOptions& options,
    int members, const std::function<void(int member, const EpochReport&)>& progress) {
  if (members < 1) {
    throw TrainError("train_ensemble: members = " + std::to_string(members) + ": must be >= 1");
  }
  const Windows windows = make_windows(stream, shape);
  std::vector<TrainResult> results;
  results.reserve(static_cast<std::size_t>(members));
  for (int i = 0; i < members; ++i) {
    TrainOptions member_options = options;
    member_options.seed = options.seed + static_cast<std::uint64_t>(i);
    std::function<void(const EpochReport&)> member_progress;
    if (progress) member_progress = [&progress, i](const EpochReport& r) { progress(i, r); };
    results.push_back(train(windows, shape, member_options, member_progress));
  }
  return results;
}

Ensemble make_ensemble(const std::vector<TrainResult>& results) {
  std::vector<Model> models;
  models.reserve(results.size());
  for (const TrainResult& result : results) models.push_back(result.model);
  return Ensemble(std::move(models));
}

}  // namespace ddc::ddcnet
