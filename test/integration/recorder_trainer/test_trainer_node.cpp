// trainer over loopback: ~/train refuses bad datasets and a second concurrent training,
// trains in a worker (progress per epoch), cancels on deactivate, and publishes a latched
// trainer/model that a late subscriber still receives and can deserialize.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "adapter_test_util.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/trainer/trainer_node.hpp"
#include "synthetic_stream.hpp"

namespace ddc::trainer {
namespace {

using namespace std::chrono_literals;
using ddc::test::bytes_of;
using ddc::test::Collector;
using ddc::test::files_in;
using ddc::test::eventually;
namespace fs = std::filesystem;
using TrainRequest = ddc_srvs::srv::Train_Request;
using TrainResponse = ddc_srvs::srv::Train_Response;
using Progress = ddc_msgs::msg::TrainerProgress;
using ModelMsg = ddc_msgs::msg::TrainerModel;
namespace State = ddc_msgs::msg::TrainerProgress_Constants;

// Domains 150–152 are this file's.
constexpr int kTrainDomain = 150;
constexpr int kModelFileDomain = 151;
constexpr int kShippedFileDomain = 152;
constexpr int kShapeDomain = 153;

constexpr int kRows = 300;
constexpr std::uint32_t kEpochs = 5;
constexpr std::uint64_t kSeed = 3;
constexpr std::uint32_t kEndless = 1'000'000;  // epochs of a training that only a cancel ends
constexpr auto kTrainingTimeout = 60s;         // 5 epochs take well under a second unloaded

using ddc::test::Scratch;

using ddc::test::param;

TrainRequest train_request(const std::string& path, std::uint32_t epochs, std::uint64_t seed = kSeed) {
  TrainRequest r;
  r.dataset_path(path);
  r.epochs(epochs);
  r.seed(seed);
  return r;
}

TEST(TrainerNode, RefusesBadDatasetsTrainsCancelsAndPublishesALatchedModel) {
  Scratch dir("trainer_it");
  test::write_stream(dir / "stream.csv", test::synthetic_stream(kRows));
  test::write_stream(dir / "short.csv", test::synthetic_stream(20));
  fs::create_directories(dir / "endless");
  test::write_stream(dir / "endless/stream.csv", test::synthetic_stream(kRows, 11));
  auto node_context = ddc::test::loopback_context(kTrainDomain, "trainer");
  auto probe_context = ddc::test::loopback_context(kTrainDomain, "probe");
  Collector<Progress> progress(probe_context, "trainer/progress", core::qos::kEvent.with_depth(1000));
  auto node = core::make_node<TrainerNode>(node_context,
                                           core::NodeOptions{"trainer", {param("model_dir", dir / "models")}});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  // Both sides: the trainer's writer must have matched the probe too, or the first (volatile)
  // samples of a training that takes milliseconds go nowhere.
  ASSERT_TRUE(progress.wait_matched()) << "trainer/progress not discovered within 10 s";
  ASSERT_TRUE(eventually([&] { return node->count_subscribers("trainer/progress") > 0; }, ddc::test::kDiscoveryTimeout))
      << "the trainer's trainer/progress writer did not match the probe within 10 s";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  core::Client<TrainRequest, TrainResponse> train(probe_context, "trainer/train");

  const TrainResponse bad = train.call(train_request(dir / "short.csv", kEpochs), 10s);
  EXPECT_FALSE(bad.accepted());
  EXPECT_NE(bad.reason().find("short.csv"), std::string::npos) << bad.reason();
  EXPECT_NE(bad.reason().find("20"), std::string::npos) << "the row count: " << bad.reason();
  const TrainResponse missing = train.call(train_request(dir / "nope.csv", kEpochs), 10s);
  EXPECT_FALSE(missing.accepted());
  EXPECT_NE(missing.reason().find("nope.csv"), std::string::npos) << missing.reason();

  // A training that runs until cancelled: a second request is refused meanwhile.
  ASSERT_TRUE(train.call(train_request(dir / "endless", kEndless), 10s).accepted());
  const TrainResponse second = train.call(train_request(dir / "stream.csv", kEpochs), 10s);
  EXPECT_FALSE(second.accepted());
  EXPECT_NE(second.reason().find("already running"), std::string::npos) << second.reason();
  ASSERT_TRUE(progress.wait_for([](const Progress& p) { return p.state() == State::STATE_TRAINING && p.epoch() >= 1; },
                                kTrainingTimeout))
      << "no per-epoch progress";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded()) << "deactivate did not stop the worker";
  EXPECT_TRUE(files_in(dir / "models").empty()) << "a cancelled training left a file";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());

  progress.clear();
  ASSERT_TRUE(train.call(train_request(dir / "stream.csv", kEpochs), 10s).accepted());
  // (A late sample of the cancelled training may still arrive: it names the other dataset.)
  const std::string dataset = dir / "stream.csv";
  const auto done = progress.wait_for(
      [&](const Progress& p) { return p.dataset_path() == dataset && p.state() != State::STATE_TRAINING; },
      kTrainingTimeout);
  ASSERT_TRUE(done) << "the training did not finish within 60 s";
  ASSERT_EQ(done->state(), State::STATE_DONE) << done->message();
  std::vector<std::uint32_t> epochs;
  for (const Progress& p : progress.samples()) {
    if (p.dataset_path() == dataset && p.state() == State::STATE_TRAINING) epochs.push_back(p.epoch());
  }
  EXPECT_EQ(epochs, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5})) << "start + one per epoch";
  const std::vector<std::string> files = files_in(dir / "models");
  ASSERT_EQ(files.size(), 1u);
  EXPECT_NE(done->message().find(files[0]), std::string::npos) << done->message();

  // A subscriber that starts now still gets the model (reliable, transient-local).
  auto late_context = ddc::test::loopback_context(kTrainDomain, "late_controller");
  Collector<ModelMsg> models(late_context, "trainer/model", core::qos::kLatched);
  const auto model = models.wait_for([](const ModelMsg&) { return true; }, ddc::test::kDiscoveryTimeout);
  ASSERT_TRUE(model) << "a late subscriber got no trainer/model within 10 s";
  const std::string bytes(model->model().begin(), model->model().end());
  EXPECT_EQ(bytes, bytes_of(files[0])) << "the message carries the file's bytes";
  EXPECT_EQ(model->checksum(), checksum_hex(bytes));
  EXPECT_EQ(model->version(), 1u);
  EXPECT_NE(model->dataset_id().find("stream.csv:fnv1a64:"), std::string::npos) << model->dataset_id();
  const ddcnet::Model decoded = ddcnet::deserialize_model(bytes, "trainer/model");
  EXPECT_EQ(decoded.metadata().seed, kSeed);
  EXPECT_EQ(decoded.metadata().epochs, static_cast<int>(kEpochs));
  EXPECT_EQ(decoded.shape().horizon, 30);
  EXPECT_EQ(decoded.shape().hidden, (std::vector<int>{80, 50, 20}));
  EXPECT_DOUBLE_EQ(model->test_loss(), decoded.metadata().test_loss);

  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
}

TEST(TrainerNode, PublishesTheModelFileAtActivateAndNamesBadPaths) {
  Scratch dir("trainer_it_model_file");
  // A model file to start from, trained offline with the core.
  test::write_stream(dir / "stream.csv", test::synthetic_stream(kRows));
  ddcnet::NetworkShape shape;
  shape.hidden = {8};
  ddcnet::TrainOptions options;
  options.epochs = 2;
  const Dataset d = load_dataset(dir / "stream.csv", shape, options);
  options.dataset_id = d.id;
  std::atomic<bool> cancel{false};
  const TrainedModel trained = run_training(d, shape, options, cancel);
  write_model_file(trained, dir / "seed.model");

  auto node_context = ddc::test::loopback_context(kModelFileDomain, "trainer");
  auto node = core::make_node<TrainerNode>(
      node_context, core::NodeOptions{"trainer", {param("model_dir", dir / "models"), param("model_file", dir / "none.model")}});
  const core::TransitionResult missing = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(missing.succeeded());
  EXPECT_NE(missing.reason.find(dir / "none.model"), std::string::npos) << missing.reason;
  EXPECT_EQ(node->state(), core::State::Unconfigured);

  { std::ofstream(dir / "a_file") << "x"; }
  ASSERT_TRUE(node->parameters().set({{"model_file", dir / "seed.model"}, {"model_dir", dir / "a_file/models"}}).successful);
  const core::TransitionResult unwritable = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(unwritable.succeeded());
  EXPECT_NE(unwritable.reason.find(dir / "a_file/models"), std::string::npos) << unwritable.reason;

  ASSERT_TRUE(node->parameters().set({{"model_dir", dir / "models"}}).successful);
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  auto late_context = ddc::test::loopback_context(kModelFileDomain, "late_controller");
  Collector<ModelMsg> models(late_context, "trainer/model", core::qos::kLatched);
  const auto model = models.wait_for([](const ModelMsg&) { return true; }, ddc::test::kDiscoveryTimeout);
  ASSERT_TRUE(model) << "the model file was not published at activate";
  EXPECT_EQ(std::string(model->model().begin(), model->model().end()), bytes_of(dir / "seed.model"));
  EXPECT_EQ(model->checksum(), trained.checksum);
  EXPECT_EQ(model->dataset_id(), d.id);
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::InactiveShutdown).succeeded());
}

TEST(TrainerNode, TrainsTheBeyondThePaperShapeItsParametersName) {
  Scratch dir("trainer_shape");
  test::write_stream(dir / "stream.csv", test::synthetic_stream(kRows));
  auto node_context = ddc::test::loopback_context(kShapeDomain, "trainer");
  auto probe_context = ddc::test::loopback_context(kShapeDomain, "probe");
  Collector<Progress> progress(probe_context, "trainer/progress", core::qos::kEvent.with_depth(1000));
  auto node = core::make_node<TrainerNode>(
      node_context, core::NodeOptions{"trainer", {param("model_dir", dir / "models"), param("past_commands", std::int64_t{2}),
                                                  param("past_speeds", std::int64_t{3}), param("delta_output", true)}});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  // Both sides: the trainer's writer must have matched the probe too, or the first (volatile)
  // samples of a training that takes milliseconds go nowhere.
  ASSERT_TRUE(progress.wait_matched()) << "trainer/progress not discovered within 10 s";
  ASSERT_TRUE(eventually([&] { return node->count_subscribers("trainer/progress") > 0; }, ddc::test::kDiscoveryTimeout))
      << "the trainer's trainer/progress writer did not match the probe within 10 s";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  core::Client<TrainRequest, TrainResponse> train(probe_context, "trainer/train");
  ASSERT_TRUE(train.call(train_request(dir / "stream.csv", kEpochs), 10s).accepted());
  const auto done = progress.wait_for([](const Progress& p) { return p.state() == State::STATE_DONE; }, kTrainingTimeout);
  ASSERT_TRUE(done) << "the training did not finish";
  const std::vector<std::string> models = files_in(dir / "models");
  ASSERT_EQ(models.size(), 1u);
  const ddcnet::Model model = ddcnet::load_model(models.front());
  EXPECT_EQ(model.shape().state_layout.past_commands, 2);
  EXPECT_EQ(model.shape().state_layout.past_speeds, 3);
  EXPECT_EQ(model.shape().state_dim, 4 + 2 + 3);
  EXPECT_EQ(model.shape().output_mode, ddcnet::OutputMode::kDelta);
}

TEST(TrainerNode, ConfiguresFromTheShippedParameterFile) {
  Scratch dir("trainer_it_shipped");
  auto context = ddc::test::loopback_context(kShippedFileDomain, "trainer");
  std::vector<core::ParameterOverride> params =
      core::load_parameter_file(std::string(DDC_CONFIG_DIR) + "/trainer.yaml", "trainer");
  params.push_back(param("model_dir", dir / "models"));  // relative to the project root in the file
  auto node = core::make_node<TrainerNode>(context, core::NodeOptions{"trainer", params});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
}

}  // namespace
}  // namespace ddc::trainer
