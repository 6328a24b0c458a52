// Windows, training reproducibility, and prediction quality on a known synthetic plant.

#include <gtest/gtest.h>

#include <cmath>

#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kPaperRows = 300;  // 60 s at 5 Hz
constexpr int kHorizon = 30;

TrainOptions quick_options(std::uint64_t seed) {
  TrainOptions o;
  o.seed = seed;
  o.epochs = 3;
  return o;
}

TEST(Windows, FollowTheStreamContract) {
  const std::vector<StreamRow> stream = test::synthetic_stream(kPaperRows, 1);
  const Windows w = make_windows(stream, NetworkShape{});
  ASSERT_EQ(w.inputs.cols(), kPaperRows - kHorizon);  // 270
  ASSERT_EQ(w.inputs.rows(), 34);
  ASSERT_EQ(w.targets.rows(), kHorizon);
  for (const int t : {0, 100, 269}) {
    const StreamRow& row = stream[static_cast<std::size_t>(t)];
    EXPECT_EQ(w.inputs(0, t), row.velocity_kmh);
    EXPECT_EQ(w.inputs(1, t), row.acceleration_mps2);
    EXPECT_EQ(w.inputs(2, t), row.joint_angle_deg);
    EXPECT_EQ(w.inputs(3, t), row.joint_velocity_dps);
    for (int k = 0; k < kHorizon; ++k) {
      // u_{t+1+k} is the command sent at tick t+k; s_{t+1+k} the speed measured at tick t+1+k.
      EXPECT_EQ(w.inputs(4 + k, t), stream[static_cast<std::size_t>(t + k)].command_deg);
      EXPECT_EQ(w.targets(k, t), stream[static_cast<std::size_t>(t + k + 1)].velocity_kmh);
    }
  }
}

TEST(Windows, RejectStreamTooShortForOneWindow) {
  try {
    make_windows(test::synthetic_stream(kHorizon, 1), NetworkShape{});
    FAIL();
  } catch (const TrainError& e) {
    EXPECT_EQ(std::string(e.what()),
              "make_windows: 30 stream rows, need at least 31 for one window of horizon 30");
  }
}

TEST(Train, HoldsOutTheNewestFifthOfTheWindows) {
  const TrainResult r =
      train(test::synthetic_stream(kPaperRows, 2), NetworkShape{}, quick_options(1));
  EXPECT_EQ(r.train_windows, 216);
  EXPECT_EQ(r.test_windows, 54);
  EXPECT_EQ(r.model.metadata().train_windows, 216);
  EXPECT_EQ(r.epochs.size(), 3u);
}

TEST(Train, SameSeedGivesIdenticalModelBitForBit) {
  const std::vector<StreamRow> stream = test::synthetic_stream(kPaperRows, 3);
  const TrainResult a = train(stream, NetworkShape{}, quick_options(7));
  const TrainResult b = train(stream, NetworkShape{}, quick_options(7));
  EXPECT_TRUE(a.model == b.model);
  EXPECT_EQ(serialize_model(a.model), serialize_model(b.model));
  for (std::size_t i = 0; i < a.epochs.size(); ++i) {
    EXPECT_EQ(a.epochs[i].train_loss, b.epochs[i].train_loss);
    EXPECT_EQ(a.epochs[i].test_loss, b.epochs[i].test_loss);
  }
}

TEST(Train, DifferentSeedGivesDifferentWeights) {
  const std::vector<StreamRow> stream = test::synthetic_stream(kPaperRows, 3);
  const TrainResult a = train(stream, NetworkShape{}, quick_options(7));
  const TrainResult b = train(stream, NetworkShape{}, quick_options(8));
  EXPECT_FALSE(a.model.layers()[0].weight == b.model.layers()[0].weight);
  EXPECT_TRUE(a.model.standardization() == b.model.standardization());  // same data
}

TEST(Train, KeepsTheEpochWithTheLowestTestLossAndReportsProgress) {
  int calls = 0;
  TrainOptions o = quick_options(4);
  o.epochs = 12;
  const TrainResult r = train(test::synthetic_stream(kPaperRows, 4), NetworkShape{}, o,
                              [&](const EpochReport& report) { EXPECT_EQ(report.epoch, ++calls); });
  EXPECT_EQ(calls, 12);
  double lowest = INFINITY;
  int lowest_epoch = 0;
  for (const EpochReport& e : r.epochs) {
    if (e.test_loss < lowest) {
      lowest = e.test_loss;
      lowest_epoch = e.epoch;
    }
    EXPECT_EQ(e.best, e.epoch == lowest_epoch);
  }
  EXPECT_EQ(r.best_epoch, lowest_epoch);
  EXPECT_EQ(r.best_test_loss, lowest);
  EXPECT_EQ(r.model.metadata().best_epoch, lowest_epoch);
  // The kept model reproduces the kept test loss (float training, double evaluation).
  const Windows w = make_windows(test::synthetic_stream(kPaperRows, 4), NetworkShape{});
  const Eigen::MatrixXd pred = r.model.predict(w.inputs.rightCols(r.test_windows));
  const double mse_kmh2 =
      (pred - w.targets.rightCols(r.test_windows)).squaredNorm() / static_cast<double>(pred.size());
  const double std = r.model.standardization().output_std;
  EXPECT_NEAR(mse_kmh2 / (std * std), r.best_test_loss, 1e-4 * r.best_test_loss);
}

TEST(Train, SkipsAFinalMiniBatchOfOneSample) {
  // 40 rows → 10 windows → 8 train; batch 7 leaves a final batch of one.
  NetworkShape shape;
  TrainOptions o = quick_options(5);
  o.batch_size = 7;
  const TrainResult r = train(test::synthetic_stream(40, 5), shape, o);
  EXPECT_EQ(r.train_windows, 8);
  EXPECT_TRUE(std::isfinite(r.epochs.back().train_loss));
}

TEST(Train, RejectsBadOptions) {
  const auto stream = test::synthetic_stream(60, 6);
  TrainOptions o;
  o.batch_size = 1;
  EXPECT_THROW(train(stream, NetworkShape{}, o), TrainError);
  o = {};
  o.test_fraction = 1.0;
  EXPECT_THROW(train(stream, NetworkShape{}, o), TrainError);
  o = {};
  o.learning_rate = -1;
  EXPECT_THROW(train(stream, NetworkShape{}, o), TrainError);
}

// The synthetic plant is a first-order lag (τ = 1 s) with 0.4 s dead time and measurement
// noise σ = 0.1 km/h. A perfect model still sees that noise in the targets (σ) and, through
// the measured speed in the initial state, in its first predicted steps, so the RMSE floor is
// about 0.1–0.15 km/h. 100 epochs do not reach it: over seeds 42–46 the held-out RMSE was
// 0.38–0.67 km/h. We demand ≤ 1.0 km/h (7× the noise floor, 1.5× the worst seed seen), and at
// least 4× better than the trivial "speed stays where it is" predictor (2.9–4.5 km/h here),
// which a network that learned nothing cannot meet. 1000 rows (200 s) rather than the
// paper's 300, so the newest fifth does not leave the training data's speed range: with 300
// rows the held-out RMSE ranged 0.5–2.1 km/h over seeds 42–44, a fact about the data, not a
// test of training.
constexpr int kQualityRows = 1000;

TEST(Train, PredictsHeldOutWindowsOfAKnownLagPlant) {
  const test::LagPlant plant{};
  const auto stream = test::synthetic_stream(kQualityRows, 42, plant);
  const TrainResult r = train(stream, NetworkShape{}, TrainOptions{});
  const Windows w = make_windows(stream, NetworkShape{});
  const Eigen::MatrixXd inputs = w.inputs.rightCols(r.test_windows);
  const Eigen::MatrixXd targets = w.targets.rightCols(r.test_windows);
  const Eigen::MatrixXd pred = r.model.predict(inputs);
  const double rmse = std::sqrt((pred - targets).squaredNorm() / static_cast<double>(pred.size()));
  Eigen::MatrixXd hold = targets;
  for (Eigen::Index t = 0; t < hold.cols(); ++t) hold.col(t).setConstant(inputs(0, t));
  const double hold_rmse =
      std::sqrt((hold - targets).squaredNorm() / static_cast<double>(hold.size()));
  RecordProperty("rmse_kmh", std::to_string(rmse));
  RecordProperty("hold_rmse_kmh", std::to_string(hold_rmse));
  EXPECT_LE(rmse, 1.0) << "hold-last-speed RMSE " << hold_rmse;
  EXPECT_LE(rmse * 4, hold_rmse);
}

}  // namespace
}  // namespace ddc::ddcnet
