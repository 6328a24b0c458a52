// Fast online adaptation (issue 12 item 4): a model trained on one plant gain, adapted with a
// few bounded gradient steps on rows of a changed gain, predicts held-out rows of that gain
// better; an update that makes the held-out error worse is rejected; masked windows never
// train on a held-out speed; bad options are refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ddc/ddcnet/adapt.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr double kTrainedGain = 0.4;  // km/h per deg of the plant the model was trained on
constexpr double kChangedGain = 0.55; // the plant during the run: a heavier foot, a stiffer map
constexpr int kTrainingRows = 600;    // 120 s
constexpr int kRunRows = 75;          // 15 s of the run: the adaptation window
constexpr int kHoldoutRows = 15;      // the newest 3 s, held out

NetworkShape small_shape() {
  NetworkShape shape;
  shape.horizon = 10;
  shape.hidden = {16, 8};
  return shape;
}

/// A first-order lag plant (τ 1 s, @p gain km/h per deg, 2 ticks dead time, 0.1 km/h noise)
/// under commands that random-walk in [5, 25] deg, from its steady state.
std::vector<StreamRow> lag_stream(int rows, double gain, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  constexpr double kTau = 1.0;
  constexpr int kDelay = 2;
  std::vector<double> commands(static_cast<std::size_t>(rows));
  double u = 15.0;
  for (double& c : commands) c = u = std::clamp(u + step(rng), 5.0, 25.0);
  std::vector<StreamRow> out;
  double v = gain * commands.front(), prev_measured = v, prev_angle = commands.front();
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    const double angle = k == 0 ? commands.front() : commands[static_cast<std::size_t>(k - 1)];
    StreamRow row;
    row.time_s = k * test::kTickS;
    row.velocity_kmh = measured;
    row.acceleration_mps2 = k == 0 ? 0.0 : (measured - prev_measured) / test::kTickS / 3.6;
    row.joint_angle_deg = angle;
    row.joint_velocity_dps = k == 0 ? 0.0 : (angle - prev_angle) / test::kTickS;
    row.command_deg = commands[static_cast<std::size_t>(k)];
    row.target_kmh = 10.0;
    out.push_back(row);
    prev_measured = measured;
    prev_angle = angle;
    const int delayed = std::max(k - kDelay, 0);
    v += test::kTickS / kTau * (gain * commands[static_cast<std::size_t>(delayed)] - v);
  }
  return out;
}

Ensemble trained_model(std::uint64_t seed) {
  TrainOptions o;
  o.seed = seed;
  o.epochs = 60;
  return make_ensemble(train_ensemble(lag_stream(kTrainingRows, kTrainedGain, 3), small_shape(), o, 2));
}

struct Split {
  MaskedWindows train, holdout;
};

Split split_run(const std::vector<StreamRow>& run, const NetworkShape& shape) {
  const int rows = static_cast<int>(run.size());
  const int split = rows - kHoldoutRows;
  return {make_masked_windows(run, shape, 0, split, split, 3), make_masked_windows(run, shape, split, rows, rows, 3)};
}

TEST(Adapt, ModelAdaptsToAChangedPlantGainAndPredictsHeldOutRowsBetter) {
  const Ensemble model = trained_model(11);
  const std::vector<StreamRow> run = lag_stream(kRunRows, kChangedGain, 21);
  const Split s = split_run(run, model.shape());
  AdaptOptions options;  // the defaults of config/controller.yaml
  const AdaptResult r = adapt(model, s.train, s.holdout, options);
  EXPECT_TRUE(r.accepted) << r.reason;
  // The adapted model predicts the changed plant's held-out rows clearly better.
  EXPECT_LT(r.candidate_mse_kmh2, 0.8 * r.current_mse_kmh2) << r.reason;
  EXPECT_DOUBLE_EQ(masked_mse_kmh2(r.model, s.holdout), r.candidate_mse_kmh2);
  EXPECT_LT(r.train_mse_after_kmh2, r.train_mse_before_kmh2);
  // It generalizes: on 15 s of the changed plant it has not seen, its error falls by a third
  // or more (1.33 -> 0.74 (km/h)^2 when this test was written).
  const std::vector<StreamRow> later = lag_stream(kRunRows, kChangedGain, 22);
  const MaskedWindows fresh = make_masked_windows(later, model.shape(), 0, kRunRows, kRunRows, 3);
  EXPECT_LT(masked_mse_kmh2(r.model, fresh), 0.67 * masked_mse_kmh2(model, fresh));
}

TEST(Adapt, UpdateThatPredictsHeldOutRowsWorseIsRejected) {
  const Ensemble model = trained_model(12);
  // The training rows come from the heavier gain, the held-out rows from a lighter one (the
  // plant changed again): the steps fit the training rows better and the held-out rows worse.
  const std::vector<StreamRow> before = lag_stream(kRunRows, kChangedGain, 23);
  const std::vector<StreamRow> after = lag_stream(kRunRows, 0.3, 27);
  const int rows = static_cast<int>(before.size());
  const MaskedWindows train = make_masked_windows(before, model.shape(), 0, rows, rows, 3);
  const MaskedWindows holdout = make_masked_windows(after, model.shape(), 0, kHoldoutRows, kHoldoutRows, 3);
  const AdaptResult r = adapt(model, train, holdout, AdaptOptions{});
  EXPECT_LT(r.train_mse_after_kmh2, r.train_mse_before_kmh2) << r.reason;
  EXPECT_GT(r.candidate_mse_kmh2, r.current_mse_kmh2) << r.reason;
  EXPECT_FALSE(r.accepted) << r.reason;
  EXPECT_TRUE(r.model.members() == model.members()) << "a rejected update leaves the model as it was";
  EXPECT_NE(r.reason.find("rejected"), std::string::npos);
}

TEST(Adapt, StepsThatWouldRaiseTheTrainingErrorAreNotTaken) {
  const Ensemble model = trained_model(15);
  const std::vector<StreamRow> run = lag_stream(kRunRows, kChangedGain, 28);
  const Split s = split_run(run, model.shape());
  AdaptOptions wild;  // steps far too long: each is halved until the training error falls
  wild.learning_rate = 1e4;
  wild.max_step_norm = 1e4;
  const AdaptResult r = adapt(model, s.train, s.holdout, wild);
  EXPECT_LE(r.train_mse_after_kmh2, r.train_mse_before_kmh2) << r.reason;
}

TEST(Adapt, UpdateOnThePlantTheModelKnowsIsNotAcceptedWithoutAMargin) {
  const Ensemble model = trained_model(13);
  const std::vector<StreamRow> run = lag_stream(kRunRows, kTrainedGain, 24);
  const Split s = split_run(run, model.shape());
  AdaptOptions options;
  options.margin = 0.5;  // an update must halve the held-out error
  const AdaptResult r = adapt(model, s.train, s.holdout, options);
  EXPECT_FALSE(r.accepted) << r.reason;
}

TEST(Adapt, MaskedWindowsNeverTrainOnHeldOutSpeeds) {
  const std::vector<StreamRow> run = lag_stream(40, kTrainedGain, 25);
  NetworkShape shape = small_shape();
  shape.state_layout = {2, 3};
  shape.state_dim = shape.state_layout.state_dim();
  const int split = 30;
  const MaskedWindows w = make_masked_windows(run, shape, 0, split, split, 2);
  ASSERT_GT(w.windows(), 0);
  // First window at t = max(K, M) = 3; the last with >= 2 known steps at t = split - 3.
  EXPECT_EQ(w.windows(), split - 3 - 3 + 1);
  for (int c = 0; c < w.windows(); ++c) {
    const int t = 3 + c;
    EXPECT_DOUBLE_EQ(w.inputs(0, c), run[static_cast<std::size_t>(t)].velocity_kmh);
    EXPECT_DOUBLE_EQ(w.inputs(4, c), run[static_cast<std::size_t>(t - 1)].command_deg);   // u_sent(t-1)
    EXPECT_DOUBLE_EQ(w.inputs(6, c), run[static_cast<std::size_t>(t - 1)].velocity_kmh);  // v_{t-1}
    for (int k = 0; k < shape.horizon; ++k) {
      const int target_row = t + k + 1;
      if (target_row < split) {
        EXPECT_EQ(w.mask(k, c), 1.0);
        EXPECT_DOUBLE_EQ(w.targets(k, c), run[static_cast<std::size_t>(target_row)].velocity_kmh);
      } else {
        EXPECT_EQ(w.mask(k, c), 0.0) << "held-out speed of row " << target_row << " in window " << t;
        EXPECT_EQ(w.targets(k, c), 0.0);
      }
      // Commands are known inputs up to the newest row, held after it.
      const int command_row = std::min(t + k, static_cast<int>(run.size()) - 1);
      EXPECT_DOUBLE_EQ(w.inputs(shape.state_dim + k, c), run[static_cast<std::size_t>(command_row)].command_deg);
    }
  }
}

TEST(Adapt, BadOptionsAndEmptyWindowsAreRefusedByName) {
  const Ensemble model = trained_model(14);
  const std::vector<StreamRow> run = lag_stream(kRunRows, kChangedGain, 26);
  const Split s = split_run(run, model.shape());
  const auto message = [&](AdaptOptions o, const MaskedWindows& holdout) -> std::string {
    try {
      adapt(model, s.train, holdout, o);
    } catch (const TrainError& e) {
      return e.what();
    }
    return "no error";
  };
  AdaptOptions o;
  o.steps = 0;
  EXPECT_NE(message(o, s.holdout).find("adapt.steps = 0"), std::string::npos);
  o = {};
  o.max_step_norm = -1;
  EXPECT_NE(message(o, s.holdout).find("adapt.max_step_norm"), std::string::npos);
  o = {};
  o.margin = 1.0;
  EXPECT_NE(message(o, s.holdout).find("adapt.margin"), std::string::npos);
  const MaskedWindows none = make_masked_windows(run, model.shape(), kRunRows, kRunRows, kRunRows, 3);
  EXPECT_NE(message({}, none).find("no held-out windows"), std::string::npos);
}

}  // namespace
}  // namespace ddc::ddcnet
