// The richer initial state (StateLayout): shape rules, windows with history, the run-time
// StateHistory that must rebuild exactly those windows, and the version-2 model file.

#include <gtest/gtest.h>

#include <cstring>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/state_history.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

constexpr int kPastCommands = 3;
constexpr int kPastSpeeds = 2;
constexpr std::size_t kVersionByte = 8;  // after the 8-byte magic

NetworkShape history_shape(int horizon = 30) {
  NetworkShape shape;
  shape.horizon = horizon;
  shape.state_layout = {kPastCommands, kPastSpeeds};
  shape.state_dim = shape.state_layout.state_dim();
  return shape;
}

// Row r holds values that name it: speed r, command 100 + r, and so on.
std::vector<StreamRow> labelled_stream(int rows) {
  std::vector<StreamRow> stream;
  for (int r = 0; r < rows; ++r) {
    stream.push_back({0.2 * r, 1.0 * r, 0.01 * r, 10.0 + r, 0.5 * r, 100.0 + r, 5.0});
  }
  return stream;
}

std::string model_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const DdcNetError& e) {
    return e.what();
  }
  return "no error";
}

void rewrite_checksum(std::string& bytes) {
  const std::uint64_t sum = fnv1a64(std::string_view(bytes).substr(0, bytes.size() - 8));
  std::memcpy(bytes.data() + bytes.size() - 8, &sum, sizeof sum);
}

TEST(StateLayout, ShapeRejectsAStateDimThatDoesNotMatchTheLayout) {
  NetworkShape shape = history_shape();
  shape.state_dim = 4;
  EXPECT_EQ(model_error([&] { shape.validate(); }),
            "network shape: state_dim = 4: must be 9 (4 measured + 3 past commands + 2 past "
            "speeds)");
  shape = history_shape();
  shape.state_layout.past_speeds = -1;
  EXPECT_EQ(model_error([&] { shape.validate(); }),
            "network shape: state_layout.past_speeds = -1: must be >= 0");
}

TEST(StateLayout, WindowsCarryPastCommandsAndSpeedsNewestFirst) {
  constexpr int kHorizon = 5;
  constexpr int kRows = 40;
  const Windows w = make_windows(labelled_stream(kRows), history_shape(kHorizon));
  // History reaches back max(K, M) = 3 rows, so the first window is at t = 3.
  ASSERT_EQ(w.inputs.cols(), kRows - kHorizon - kPastCommands);
  ASSERT_EQ(w.inputs.rows(), 9 + kHorizon);
  for (const int c : {0, 10, 31}) {
    const int t = c + kPastCommands;
    const Eigen::VectorXd x = w.inputs.col(c);
    EXPECT_EQ(x(0), 1.0 * t);          // v_t
    EXPECT_EQ(x(2), 10.0 + t);         // θ_t
    EXPECT_EQ(x(4), 100.0 + (t - 1));  // command sent at t−1
    EXPECT_EQ(x(5), 100.0 + (t - 2));
    EXPECT_EQ(x(6), 100.0 + (t - 3));
    EXPECT_EQ(x(7), 1.0 * (t - 1));  // v_{t−1}
    EXPECT_EQ(x(8), 1.0 * (t - 2));  // v_{t−2}
    for (int k = 0; k < kHorizon; ++k) {
      EXPECT_EQ(x(9 + k), 100.0 + (t + k));           // u_{t+1+k} = command of row t+k
      EXPECT_EQ(w.targets(k, c), 1.0 * (t + k + 1));  // s_{t+1+k}
    }
  }
}

TEST(StateLayout, WindowsNeedTheHistoryRowsToo) {
  EXPECT_EQ(model_error([&] { make_windows(labelled_stream(33), history_shape()); }),
            "make_windows: 33 stream rows, need at least 34 for one window of horizon 30 after "
            "3 rows of history");
}

TEST(StateHistory, RebuildsExactlyTheTrainingWindowsStates) {
  const std::vector<StreamRow> stream = test::synthetic_stream(120, 3);
  const NetworkShape shape = history_shape();
  const Windows w = make_windows(stream, shape);
  StateHistory history(shape.state_layout);
  int compared = 0;
  for (std::size_t r = 0; r < stream.size(); ++r) {
    const std::span<const double> state = history.state(stream[r]);
    ASSERT_EQ(std::ssize(state), shape.state_dim);
    const auto c = static_cast<Eigen::Index>(r) - shape.state_layout.history_ticks();
    if (c >= 0 && c < w.inputs.cols()) {
      for (int i = 0; i < shape.state_dim; ++i) {
        ASSERT_EQ(state[static_cast<std::size_t>(i)], w.inputs(i, c)) << "row " << r << " i " << i;
      }
      ++compared;
    }
    history.push(stream[r]);
  }
  EXPECT_EQ(compared, w.inputs.cols());
}

// Element by element on purpose: GCC 12.2 with -march=native (AVX-512) miscompiles a
// std::vector<double>{k, k, 0.0, 0.0} literal into {k, k, k, k}.
void expect_history(std::span<const double> state, double command1, double command2, double speed1,
                    double speed2) {
  ASSERT_EQ(state.size(), 8u);
  EXPECT_EQ(state[4], command1);
  EXPECT_EQ(state[5], command2);
  EXPECT_EQ(state[6], speed1);
  EXPECT_EQ(state[7], speed2);
}

TEST(StateHistory, PadsTheStartWithTheInitialCommandAndTheOldestSpeed) {
  constexpr double kInitialDeg = 7.0;
  StateHistory history({2, 2}, kInitialDeg);
  const std::vector<StreamRow> rows = labelled_stream(3);
  // History part of i_t: u_sent(t−1), u_sent(t−2), v_{t−1}, v_{t−2}.
  expect_history(history.state(rows[0]), kInitialDeg, kInitialDeg, 0.0, 0.0);
  history.push(rows[0]);
  expect_history(history.state(rows[1]), 100.0, kInitialDeg, 0.0, 0.0);
  history.push(rows[1]);
  expect_history(history.state(rows[2]), 101.0, 100.0, 1.0, 0.0);
  history.reset(kInitialDeg);
  EXPECT_EQ(history.pushed(), 0);
  expect_history(history.state(rows[2]), kInitialDeg, kInitialDeg, 2.0, 2.0);
}

TEST(StateHistory, RejectsNonFiniteInput) {
  StateHistory history({1, 1});
  StreamRow row;
  row.command_deg = std::nan("");
  EXPECT_EQ(model_error([&] { history.push(row); }),
            "state history: command_deg = nan: must be finite");
  EXPECT_EQ(history.pushed(), 0);
}

TEST(ModelFileVersion2, RoundTripsTheStateLayoutAndOutputMode) {
  NetworkShape shape = history_shape(4);
  shape.hidden = {5};
  shape.output_mode = OutputMode::kDelta;
  const Model model = test::random_model(shape, 21);
  const std::string bytes = serialize_model(model);
  EXPECT_EQ(bytes[kVersionByte], 2);
  const Model back = deserialize_model(bytes, "memory");
  EXPECT_TRUE(back == model);
  EXPECT_EQ(back.shape().state_layout.past_commands, kPastCommands);
  EXPECT_EQ(back.shape().output_mode, OutputMode::kDelta);
}

TEST(ModelFileVersion2, PaperModelsStayVersion1) {
  const std::string bytes = serialize_model(test::random_model(NetworkShape{}, 22));
  EXPECT_EQ(bytes[kVersionByte], 1);
  EXPECT_TRUE(deserialize_model(bytes, "memory") == test::random_model(NetworkShape{}, 22));
}

TEST(ModelFileVersion2, RejectsAnUnknownOutputMode) {
  NetworkShape shape = history_shape(2);
  shape.hidden = {};
  shape.output_mode = OutputMode::kDelta;
  std::string bytes = serialize_model(test::random_model(shape, 23));
  // Payload: 4 sizes, hidden count (0), past_commands, past_speeds, output_mode.
  const std::size_t mode_byte = 20 + 5 * 4 + 2 * 4;
  ASSERT_EQ(bytes[mode_byte], 1);
  bytes[mode_byte] = 7;
  rewrite_checksum(bytes);
  EXPECT_EQ(model_error([&] { deserialize_model(bytes, "m.bin"); }),
            "m.bin: shape.output_mode = 7: must be 0 or 1");
}

TEST(StateLayout, TrainsAndSolvesOnTheLongerState) {
  const std::vector<StreamRow> stream = test::synthetic_stream(200, 5);
  TrainOptions options;
  options.epochs = 3;
  const TrainResult r = train(stream, history_shape(), options);
  EXPECT_EQ(r.train_windows + r.test_windows, 200 - 30 - kPastCommands);
  EXPECT_EQ(r.model.shape().state_layout, (StateLayout{kPastCommands, kPastSpeeds}));
  EXPECT_EQ(r.model.standardization().state_mean.size(), 9);
  // The first past-command input is standardized with the statistics of the command column.
  const Windows w = make_windows(stream, history_shape());
  EXPECT_NEAR(r.model.standardization().state_mean(4),
              w.inputs.row(4).leftCols(r.train_windows).mean(), 1e-9);

  DdcOptimizer optimizer(r.model, OptimizerParams{});
  StateHistory history(r.model.shape().state_layout);
  const double target = 8.0;
  for (std::size_t t = 0; t < 5; ++t) {
    const auto solution = optimizer.solve(history.state(stream[t]), std::span(&target, 1));
    StreamRow done = stream[t];
    done.command_deg = solution.commands_deg[0];
    history.push(done);
  }
  const std::array<double, 4> paper_state = {1.0, 0.0, 10.0, 0.0};
  EXPECT_EQ(model_error([&] { optimizer.solve(paper_state, std::span(&target, 1)); }),
            "optimizer: state has 4 values, model needs 9");
}

}  // namespace
}  // namespace ddc::ddcnet
