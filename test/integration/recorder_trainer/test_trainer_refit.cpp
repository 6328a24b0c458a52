// trainer closed-loop refit over loopback, in sim time: the trainer follows the session named on
// recorder/status, re-reads its growing stream.csv every refit.period_s, skips while the
// session is too short, does not publish a refit that does not predict the newest rows better,
// and publishes one on trainer/model (with both held-out losses) when the new data does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "adapter_test_util.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/train.hpp"
#include "ddc/trainer/trainer_node.hpp"
#include "synthetic_stream.hpp"

namespace ddc::trainer {
namespace {

using namespace std::chrono_literals;
using ddc::test::Collector;
using ddc::test::eventually;
namespace fs = std::filesystem;
using Progress = ddc_msgs::msg::TrainerProgress;
using ModelMsg = ddc_msgs::msg::TrainerModel;
namespace State = ddc_msgs::msg::TrainerProgress_Constants;

// Domains 156–159 are this file's.
constexpr int kRefitDomain = 156;
constexpr int kBadConfigDomain = 157;

constexpr std::int64_t kSecondNs = 1'000'000'000;
constexpr std::int64_t kStartNs = 1000 * kSecondNs;
constexpr auto kRefitTimeout = 60s;  // a 60-epoch refit of ~400 small windows: well under 1 s unloaded

using ddc::test::Scratch;

using ddc::test::param;

/// A lag car (τ 1 s, 0.4 km/h per deg, 2 ticks dead time, 0.1 km/h noise) under commands that
/// random-walk inside [low_deg, high_deg]: each command range is a regime of speeds a model
/// knows only if its data visited it. Starts in the regime's steady state at start_s.
std::vector<ddcnet::StreamRow> regime_stream(int rows, double low_deg, double high_deg, unsigned seed,
                                             double start_s) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  constexpr double kTick = 0.2, kTau = 1.0, kGain = 0.4;
  std::vector<double> u(static_cast<std::size_t>(rows));
  double c = 0.5 * (low_deg + high_deg);
  for (double& x : u) x = c = std::clamp(c + step(rng), low_deg, high_deg);
  std::vector<ddcnet::StreamRow> out;
  double v = kGain * u.front(), prev_v = v, prev_angle = u.front();
  for (int k = 0; k < rows; ++k) {
    const double measured = v + noise(rng);
    const double angle = k == 0 ? u.front() : u[static_cast<std::size_t>(k - 1)];
    ddcnet::StreamRow r;
    r.time_s = start_s + k * kTick;
    r.velocity_kmh = measured;
    r.acceleration_mps2 = k == 0 ? 0 : (measured - prev_v) / kTick / 3.6;
    r.joint_angle_deg = angle;
    r.joint_velocity_dps = k == 0 ? 0 : (angle - prev_angle) / kTick;
    r.command_deg = u[static_cast<std::size_t>(k)];
    r.target_kmh = 10;
    out.push_back(r);
    prev_v = measured;
    prev_angle = angle;
    v += kTick / kTau * (kGain * u[static_cast<std::size_t>(std::max(k - 2, 0))] - v);
  }
  return out;
}

ddcnet::NetworkShape small_shape() {
  ddcnet::NetworkShape shape;
  shape.horizon = 10;
  shape.hidden = {16, 8};
  return shape;
}

/// Holdout MSE pair "candidate X vs current Y" from a refit's progress text.
std::pair<double, double> losses_in(const std::string& text) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("candidate ([0-9.e+-]+) vs current ([0-9.e+-]+)"))) return {-1, -1};
  return {std::stod(m[1]), std::stod(m[2])};
}

TEST(TrainerRefit, PublishesARefitOnlyWhenTheSessionsNewRowsArePredictedBetter) {
  Scratch dir("trainer_it_refit");
  // Exploration and the model in use know only low speeds (commands 0–15 deg, 0–6 km/h).
  const std::vector<ddcnet::StreamRow> exploration = regime_stream(300, 0.0, 15.0, 1, 0.0);
  test::write_stream(dir / "exploration.csv", exploration);
  ddcnet::TrainOptions options;
  options.seed = 4;
  options.epochs = 60;
  options.dataset_id = "exploration.csv";
  const ddcnet::Model seed_model = ddcnet::train(exploration, small_shape(), options).model;
  ddcnet::save_model(seed_model, dir / "seed.model");

  // The session being recorded: stream.csv grows between refits.
  fs::create_directories(dir / "session");
  const std::string stream = dir / "session/stream.csv";
  test::write_stream(stream, regime_stream(20, 0.0, 15.0, 2, 500.0));

  auto node_context = ddc::test::loopback_context(kRefitDomain, "trainer");
  auto probe_context = ddc::test::loopback_context(kRefitDomain, "probe");
  Collector<Progress> progress(probe_context, "trainer/progress", core::qos::kEvent.with_depth(1000));
  Collector<ModelMsg> models(probe_context, "trainer/model", core::qos::kLatched.with_depth(10));
  core::Publisher<rosgraph_msgs::msg::Clock> clock(probe_context, "rt/clock", core::qos::kClock);
  core::Publisher<ddc_msgs::msg::RecorderStatus> recorder(probe_context, "rt/recorder/status", core::qos::kEvent);
  auto node = core::make_node<TrainerNode>(
      node_context,
      core::NodeOptions{"trainer",
                        {param("model_dir", dir / "models"), param("model_file", dir / "seed.model"),
                         param("use_sim_time", true), param("refit.enabled", true),
                         param("refit.exploration_path", dir / "exploration.csv"), param("refit.period_s", 1.0),
                         param("refit.window_s", 30.0), param("refit.epochs", std::int64_t{60}),
                         param("refit.holdout_fraction", 0.5), param("refit.margin", 0.3),
                         param("progress_every_epochs", std::int64_t{20})}});
  ASSERT_TRUE(eventually([&] { return clock.matched_subscriptions() > 0; }, ddc::test::kDiscoveryTimeout));
  std::int64_t now = kStartNs;
  const auto advance = [&](std::int64_t by_ns) {
    now += by_ns;
    rosgraph_msgs::msg::Clock c;
    c.clock(core::to_time_msg(now));
    return eventually([&] {
      clock.publish(c);
      return node->now_ns() == now;
    });
  };
  ASSERT_TRUE(advance(0));
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(progress.wait_matched());
  ASSERT_TRUE(eventually([&] { return recorder.matched_subscriptions() > 0; }, ddc::test::kDiscoveryTimeout));
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(models.wait_for([](const ModelMsg& m) { return m.version() == 1; }, ddc::test::kDiscoveryTimeout))
      << "the model file was not published at activate";
  ASSERT_TRUE(advance(kSecondNs / 2));  // refits fall due at +1 s, +2 s, …: each advance below crosses one

  // The outcome of the refit that falls due at the next advance: its first trainer/progress
  // about the session that is not "training".
  const auto next_outcome = [&]() -> std::optional<Progress> {
    progress.clear();
    if (!advance(kSecondNs)) return std::nullopt;
    return progress.wait_for(
        [&](const Progress& p) { return p.dataset_path() == stream && p.state() != State::STATE_TRAINING; },
        kRefitTimeout);
  };

  // 0. Until recorder/status has named the session, refits are skipped for want of it.
  std::optional<Progress> p;
  for (int attempt = 0; attempt < 20 && !p; ++attempt) {
    ddc_msgs::msg::RecorderStatus status;
    status.session_dir(dir / "session");
    recorder.publish(status);
    progress.clear();
    ASSERT_TRUE(advance(kSecondNs));
    const auto any = progress.wait_for([](const Progress& q) { return q.state() != State::STATE_TRAINING; },
                                       kRefitTimeout);
    ASSERT_TRUE(any) << "a due refit said nothing";
    if (any->dataset_path() == stream) {
      p = any;
    } else {
      EXPECT_NE(any->message().find("no recording session"), std::string::npos) << any->message();
    }
  }
  ASSERT_TRUE(p) << "no refit of the recorder's session";
  // 20 rows: too few for 5 holdout windows of horizon 10 → no training at all.
  EXPECT_EQ(p->state(), State::STATE_IDLE);
  EXPECT_NE(p->message().find("refit skipped: 20 recent rows"), std::string::npos) << p->message();

  // 1. 150 rows in the known regime: the candidate is no better by the 30 % margin → nothing published.
  test::write_stream(stream, regime_stream(150, 0.0, 15.0, 2, 500.0));
  p = next_outcome();
  ASSERT_TRUE(p) << "no refit outcome within 60 s";
  EXPECT_EQ(p->state(), State::STATE_IDLE) << p->message();
  EXPECT_NE(p->message().find("refit rejected"), std::string::npos) << p->message();
  const auto [rejected_candidate, rejected_current] = losses_in(p->message());
  EXPECT_GE(rejected_candidate, 0.7 * rejected_current) << p->message();
  EXPECT_EQ(models.size(), 1u) << "a rejected refit was published";
  EXPECT_FALSE(fs::exists(dir / "models") && !fs::is_empty(dir / "models")) << "a rejected refit wrote a file";

  // 2. The car moves into a new regime (commands 30–45 deg, 12–18 km/h): the 30 s window now
  // holds only it, the candidate learns it and predicts the held-out newest rows far better.
  std::vector<ddcnet::StreamRow> grown = regime_stream(150, 0.0, 15.0, 2, 500.0);
  const std::vector<ddcnet::StreamRow> high = regime_stream(150, 30.0, 45.0, 3, grown.back().time_s + 0.2);
  grown.insert(grown.end(), high.begin(), high.end());
  test::write_stream(stream, grown);
  p = next_outcome();
  ASSERT_TRUE(p) << "no refit outcome within 60 s";
  ASSERT_EQ(p->state(), State::STATE_DONE) << p->message();
  EXPECT_NE(p->message().find("refit accepted"), std::string::npos) << p->message();
  const auto [candidate, current] = losses_in(p->message());
  ASSERT_GT(current, 0) << p->message();
  EXPECT_LT(candidate, 0.7 * current) << p->message();

  const auto model = models.wait_for([](const ModelMsg& m) { return m.version() == 2; });
  ASSERT_TRUE(model) << "the accepted refit was not published";
  EXPECT_NEAR(model->test_loss(), candidate, 1e-3 * candidate) << "test_loss = the candidate's holdout MSE";
  const std::string bytes(model->model().begin(), model->model().end());
  const ddcnet::Model decoded = ddcnet::deserialize_model(bytes, "trainer/model");
  EXPECT_EQ(decoded.shape(), seed_model.shape()) << "the refit keeps the shape of the model in use";
  EXPECT_NE(model->dataset_id().find("exploration.csv:fnv1a64:"), std::string::npos) << model->dataset_id();
  EXPECT_NE(model->dataset_id().find("session/stream.csv:fnv1a64:"), std::string::npos) << model->dataset_id();
  // Written like a trained model, and that file is the message's bytes.
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / "models")) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_NE(p->message().find(files[0].string()), std::string::npos) << p->message();
  std::ifstream in(files[0], std::ios::binary);
  std::ostringstream file_bytes;
  file_bytes << in.rdbuf();
  EXPECT_EQ(file_bytes.str(), bytes);

  // The new holdout is now judged against the refit model, which already knows the regime:
  // the same data again gives no further model.
  p = next_outcome();
  ASSERT_TRUE(p);
  EXPECT_NE(p->message().find("refit rejected"), std::string::npos) << p->message();
  EXPECT_EQ(models.size(), 2u);

  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
}

TEST(TrainerRefit, ConfigureNamesAMissingExplorationPath) {
  Scratch dir("trainer_it_refit_config");
  auto context = ddc::test::loopback_context(kBadConfigDomain, "trainer");
  auto node = core::make_node<TrainerNode>(
      context, core::NodeOptions{"trainer",
                                 {param("model_dir", dir / "models"), param("refit.enabled", true),
                                  param("refit.exploration_path", dir / "nope")}});
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(r.succeeded());
  EXPECT_NE(r.reason.find("refit.exploration_path"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find(dir / "nope"), std::string::npos) << r.reason;
  EXPECT_EQ(node->state(), core::State::Unconfigured);
  // Off (the default), the same path is not looked at.
  ASSERT_TRUE(node->parameters().set({{"refit.enabled", false}}).successful);
  EXPECT_TRUE(node->trigger(core::Transition::Configure).succeeded());
}

}  // namespace
}  // namespace ddc::trainer
