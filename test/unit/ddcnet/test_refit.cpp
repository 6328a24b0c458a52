// Closed-loop refit: a model that never saw a regime is replaced by a refit that includes it
// (judged on held-out closed-loop rows), a worse candidate is rejected, too little recent data
// trains nothing, and only the recent window's older rows train the candidate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ddc/ddcnet/refit.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

// Small and quick: a 10-tick horizon and two narrow hidden layers learn the lag plant below
// to a held-out RMSE of a few tenths of a km/h in 60 epochs.
NetworkShape small_shape() {
  NetworkShape shape;
  shape.horizon = 10;
  shape.hidden = {16, 8};
  return shape;
}

TrainOptions small_training(std::uint64_t seed = 5, int epochs = 60) {
  TrainOptions o;
  o.seed = seed;
  o.epochs = epochs;
  return o;
}

/// The lag plant of test_helpers (τ 1 s, 0.4 km/h per deg, 2 ticks dead time, 0.1 km/h noise)
/// under commands that random-walk inside [low_deg, high_deg]: each range is a regime of
/// speeds the model sees only if the data visits it. time_s starts at start_s.
std::vector<StreamRow> regime_stream(int rows, double low_deg, double high_deg, std::uint64_t seed,
                                     double start_s = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  constexpr double kTau = 1.0, kGain = 0.4;
  constexpr int kDelay = 2;
  std::vector<double> commands(static_cast<std::size_t>(rows));
  double u = 0.5 * (low_deg + high_deg);
  for (double& c : commands) c = u = std::clamp(u + step(rng), low_deg, high_deg);
  std::vector<StreamRow> out;
  // Start at the regime's steady state so the whole stream lies in it.
  double v = kGain * commands.front(), prev_measured = v, prev_angle = commands.front();
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    const double angle = k == 0 ? commands.front() : commands[static_cast<std::size_t>(k - 1)];
    StreamRow row;
    row.time_s = start_s + k * test::kTickS;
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
    v += test::kTickS / kTau * (kGain * commands[static_cast<std::size_t>(delayed)] - v);
  }
  return out;
}

RefitOptions refit_options(std::uint64_t seed = 9) {
  RefitOptions o;
  o.training = small_training(seed);
  o.window_s = 60.0;
  o.holdout_fraction = 0.3;
  o.margin = 0.05;
  return o;
}

TEST(Refit, ModelOfOneRegimeIsReplacedByARefitThatIncludesTheNewOne) {
  // Exploration at low speeds (commands 0–15 deg → 0–6 km/h); closed loop at high speeds
  // (30–45 deg → 12–18 km/h), where the current model has to extrapolate.
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training()).model;
  const std::vector<StreamRow> closed_loop = regime_stream(200, 30.0, 45.0, 2, 100.0);

  int epochs_seen = 0;
  const RefitResult r = refit(exploration, closed_loop, current, refit_options(),
                              [&](const EpochReport&) { ++epochs_seen; });
  ASSERT_EQ(r.outcome, RefitOutcome::kAccepted) << r.reason;
  ASSERT_TRUE(r.candidate.has_value());
  EXPECT_EQ(epochs_seen, 60);
  EXPECT_EQ(r.candidate->shape(), current.shape());
  // 200 rows: the newest ceil(0.3 · 200) = 60 are held out; each part gives rows − N windows.
  EXPECT_EQ(r.recent_rows, 200);
  EXPECT_EQ(r.holdout_rows, 60);
  EXPECT_EQ(r.holdout_windows, 50);
  EXPECT_EQ(r.recent_train_windows, 130);
  EXPECT_EQ(r.exploration_windows, 290);
  // Much better on the new regime, by more than the margin.
  EXPECT_LT(r.candidate_loss_kmh2, 0.5 * r.current_loss_kmh2) << r.reason;

  // The losses are the models' own predictions on data from the new regime, held out: an
  // independent stream of it agrees on which model is better.
  const Windows fresh = make_windows(regime_stream(120, 30.0, 45.0, 77), small_shape());
  EXPECT_LT(prediction_mse_kmh2(*r.candidate, fresh), prediction_mse_kmh2(current, fresh));

  // Deterministic: the same inputs and seed give the same candidate bit for bit.
  const RefitResult again = refit(exploration, closed_loop, current, refit_options());
  ASSERT_TRUE(again.candidate.has_value());
  EXPECT_TRUE(*again.candidate == *r.candidate);
  EXPECT_EQ(again.candidate_loss_kmh2, r.candidate_loss_kmh2);
}

TEST(Refit, HoldoutRowsNeverTrainTheCandidate) {
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training()).model;
  const std::vector<StreamRow> closed_loop = regime_stream(200, 30.0, 45.0, 2, 100.0);
  std::vector<StreamRow> changed = closed_loop;
  for (std::size_t i = 140; i < changed.size(); ++i) changed[i].velocity_kmh += 3.0;  // holdout

  const RefitResult a = refit(exploration, closed_loop, current, refit_options());
  const RefitResult b = refit(exploration, changed, current, refit_options());
  ASSERT_TRUE(a.candidate && b.candidate);
  EXPECT_TRUE(*a.candidate == *b.candidate) << "a holdout row changed the candidate";
  EXPECT_NE(a.candidate_loss_kmh2, b.candidate_loss_kmh2) << "the holdout is what is compared on";

  // A row of the training part does change it.
  std::vector<StreamRow> trained_on = closed_loop;
  trained_on[50].velocity_kmh += 3.0;
  const RefitResult c = refit(exploration, trained_on, current, refit_options());
  ASSERT_TRUE(c.candidate);
  EXPECT_FALSE(*a.candidate == *c.candidate);
}

TEST(Refit, WorseCandidateIsRejected) {
  // The current model already knows both regimes (trained long on both); a candidate of one
  // epoch is far worse on the holdout.
  std::vector<StreamRow> both = regime_stream(300, 0.0, 15.0, 1);
  const std::vector<StreamRow> high = regime_stream(300, 30.0, 45.0, 3, both.back().time_s + 0.2);
  both.insert(both.end(), high.begin(), high.end());
  const Model current = train(both, small_shape(), small_training(5, 150)).model;
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const std::vector<StreamRow> closed_loop = regime_stream(200, 30.0, 45.0, 2, 400.0);

  RefitOptions options = refit_options();
  options.training.epochs = 1;
  const RefitResult r = refit(exploration, closed_loop, current, options);
  EXPECT_EQ(r.outcome, RefitOutcome::kRejected) << r.reason;
  ASSERT_TRUE(r.candidate.has_value()) << "a rejected refit still reports its candidate";
  EXPECT_GE(r.candidate_loss_kmh2, (1 - options.margin) * r.current_loss_kmh2) << r.reason;
  EXPECT_NE(r.reason.find("rejected"), std::string::npos);
}

TEST(Refit, BetterCandidateWithinTheMarginIsRejected) {
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training()).model;
  const std::vector<StreamRow> closed_loop = regime_stream(200, 30.0, 45.0, 2, 100.0);
  RefitOptions options = refit_options();
  const RefitResult accepted = refit(exploration, closed_loop, current, options);
  ASSERT_EQ(accepted.outcome, RefitOutcome::kAccepted) << accepted.reason;
  // The same candidate, but a margin larger than its improvement.
  options.margin = 1.0 - 0.5 * accepted.candidate_loss_kmh2 / accepted.current_loss_kmh2;
  ASSERT_LT(options.margin, 1.0);
  const RefitResult r = refit(exploration, closed_loop, current, options);
  EXPECT_EQ(r.outcome, RefitOutcome::kRejected) << r.reason;
  EXPECT_EQ(r.candidate_loss_kmh2, accepted.candidate_loss_kmh2);
}

TEST(Refit, TooLittleRecentDataTrainsNothing) {
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training(5, 5)).model;
  bool trained = false;
  const auto progress = [&](const EpochReport&) { trained = true; };
  // 40 rows: 12 held out give 2 windows, 28 give 18; 5 holdout windows are needed.
  const RefitResult r =
      refit(exploration, regime_stream(40, 30.0, 45.0, 2, 100.0), current, refit_options(), progress);
  EXPECT_EQ(r.outcome, RefitOutcome::kTooLittleData);
  EXPECT_FALSE(r.candidate.has_value());
  EXPECT_FALSE(trained);
  EXPECT_EQ(r.holdout_windows, 2);
  EXPECT_TRUE(std::isnan(r.current_loss_kmh2));
  EXPECT_NE(r.reason.find("40 recent rows"), std::string::npos) << r.reason;
  // No closed-loop rows at all.
  const RefitResult empty = refit(exploration, {}, current, refit_options(), progress);
  EXPECT_EQ(empty.outcome, RefitOutcome::kTooLittleData);
  EXPECT_EQ(empty.recent_rows, 0);
  EXPECT_FALSE(trained);
}

TEST(Refit, OnlyTheNewestWindowAndSegmentCount) {
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training(5, 5)).model;
  RefitOptions options = refit_options();
  options.training.epochs = 2;
  // 300 rows at 0.2 s: a 20 s window holds the newest 100.
  options.window_s = 20.0;
  const std::vector<StreamRow> long_run = regime_stream(300, 30.0, 45.0, 2, 100.0);
  EXPECT_EQ(refit(exploration, long_run, current, options).recent_rows, 100);
  // A pause longer than max_gap_s: only the rows after it count.
  std::vector<StreamRow> paused = regime_stream(60, 30.0, 45.0, 2, 100.0);
  const std::vector<StreamRow> after = regime_stream(70, 30.0, 45.0, 4, paused.back().time_s + 5.0);
  paused.insert(paused.end(), after.begin(), after.end());
  EXPECT_EQ(refit(exploration, paused, current, options).recent_rows, 70);
}

TEST(Refit, BadOptionsAreRefusedByName) {
  const std::vector<StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1);
  const Model current = train(exploration, small_shape(), small_training(5, 2)).model;
  const std::vector<StreamRow> closed_loop = regime_stream(200, 30.0, 45.0, 2, 100.0);
  const auto message = [&](RefitOptions o) {
    try {
      refit(exploration, closed_loop, current, o);
    } catch (const TrainError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  RefitOptions o = refit_options();
  o.holdout_fraction = 1.0;
  EXPECT_NE(message(o).find("holdout_fraction"), std::string::npos);
  o = refit_options();
  o.margin = -0.1;
  EXPECT_NE(message(o).find("margin"), std::string::npos);
  o = refit_options();
  o.window_s = 0;
  EXPECT_NE(message(o).find("window_s"), std::string::npos);
}

}  // namespace
}  // namespace ddc::ddcnet
