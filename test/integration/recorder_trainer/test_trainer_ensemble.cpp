// trainer with ensemble_members (beyond the paper, issue 7 item 5) over loopback: ~/train with
// ensemble_members:=3 writes an ensemble file and publishes its bytes on trainer/model (3
// members, seeds seed..seed+2, test_loss their mean); an ensemble model_file is published at
// activate; refit.enabled with an ensemble fails configure naming both parameters.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "adapter_test_util.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/trainer/trainer_node.hpp"
#include "synthetic_stream.hpp"

namespace ddc::trainer {
namespace {

using namespace std::chrono_literals;
using ddc::test::bytes_of;
using ddc::test::Collector;
using ddc::test::eventually;
using ddc::test::files_in;
using ddc::test::param;
using ddc::test::Scratch;
namespace fs = std::filesystem;
using TrainRequest = ddc_srvs::srv::Train_Request;
using TrainResponse = ddc_srvs::srv::Train_Response;
using Progress = ddc_msgs::msg::TrainerProgress;
using ModelMsg = ddc_msgs::msg::TrainerModel;
namespace State = ddc_msgs::msg::TrainerProgress_Constants;

// Domains 210–212 are this file's.
constexpr int kEnsembleTrainDomain = 210;
constexpr int kEnsembleFileDomain = 211;
constexpr int kEnsembleRefitDomain = 212;

constexpr int kRows = 300;
constexpr std::uint32_t kEpochs = 3;
constexpr std::uint64_t kSeed = 5;
constexpr auto kTrainingTimeout = 60s;  // 3 × 3 epochs of a small network take well under a second unloaded

TEST(TrainerEnsemble, ThreeMembersAreTrainedWrittenAndPublishedAsOneEnsemble) {
  Scratch dir("trainer_it_ensemble");
  test::write_stream(dir / "stream.csv", test::synthetic_stream(kRows));
  auto node_context = ddc::test::loopback_context(kEnsembleTrainDomain, "trainer");
  auto probe_context = ddc::test::loopback_context(kEnsembleTrainDomain, "probe");
  Collector<Progress> progress(probe_context, "trainer/progress", core::qos::kEvent.with_depth(1000));
  auto node = core::make_node<TrainerNode>(
      node_context, core::NodeOptions{"trainer",
                                      {param("model_dir", dir / "models"), param("hidden", std::vector<std::int64_t>{8}),
                                       param("ensemble_members", std::int64_t{3})}});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  // Both sides: the trainer's writer must have matched the probe too, or the first (volatile)
  // samples of a training that takes milliseconds go nowhere.
  ASSERT_TRUE(progress.wait_matched()) << "trainer/progress not discovered within 10 s";
  ASSERT_TRUE(eventually([&] { return node->count_subscribers("trainer/progress") > 0; }, ddc::test::kDiscoveryTimeout))
      << "the trainer's trainer/progress writer did not match the probe within 10 s";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  core::Client<TrainRequest, TrainResponse> train(probe_context, "trainer/train");
  TrainRequest request;
  request.dataset_path(dir / "stream.csv");
  request.epochs(kEpochs);
  request.seed(kSeed);
  ASSERT_TRUE(train.call(request, 10s).accepted());
  const std::string dataset = dir / "stream.csv";
  const auto done = progress.wait_for(
      [&](const Progress& p) { return p.dataset_path() == dataset && p.state() != State::STATE_TRAINING; },
      kTrainingTimeout);
  ASSERT_TRUE(done) << "the training did not finish";
  ASSERT_EQ(done->state(), State::STATE_DONE) << done->message();
  std::vector<std::uint32_t> epochs;
  for (const Progress& p : progress.samples()) {
    if (p.dataset_path() == dataset && p.state() == State::STATE_TRAINING) {
      epochs.push_back(p.epoch());
      EXPECT_EQ(p.epochs(), 3 * kEpochs) << "epochs count over all members";
    }
  }
  EXPECT_EQ(epochs, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9})) << "start + one per member epoch";
  const std::vector<std::string> files = files_in(dir / "models");
  ASSERT_EQ(files.size(), 1u);
  EXPECT_NE(files[0].find("_s" + std::to_string(kSeed) + "_v1.model"), std::string::npos) << files[0];

  auto late_context = ddc::test::loopback_context(kEnsembleTrainDomain, "late_controller");
  Collector<ModelMsg> models(late_context, "trainer/model", core::qos::kLatched);
  const auto model = models.wait_for([](const ModelMsg&) { return true; }, ddc::test::kDiscoveryTimeout);
  ASSERT_TRUE(model) << "a late subscriber got no trainer/model within 10 s";
  const std::string bytes(model->model().begin(), model->model().end());
  EXPECT_EQ(bytes, bytes_of(files[0])) << "the message carries the file's bytes";
  EXPECT_EQ(bytes.substr(0, 8), "DDCNETEN");
  EXPECT_EQ(model->checksum(), checksum_hex(bytes));
  const ddcnet::Ensemble decoded = ddcnet::deserialize_ensemble(bytes, "trainer/model");
  ASSERT_EQ(decoded.size(), 3);
  double loss_sum = 0;
  for (int k = 0; k < 3; ++k) {
    const ddcnet::TrainingMetadata& meta = decoded.members()[static_cast<std::size_t>(k)].metadata();
    EXPECT_EQ(meta.seed, kSeed + static_cast<std::uint64_t>(k)) << "member " << k;
    EXPECT_EQ(meta.epochs, static_cast<int>(kEpochs));
    EXPECT_EQ(meta.dataset_id, model->dataset_id());
    loss_sum += meta.test_loss;
  }
  EXPECT_DOUBLE_EQ(model->test_loss(), loss_sum / 3);
  EXPECT_EQ(decoded.shape().hidden, (std::vector<int>{8}));

  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
}

TEST(TrainerEnsemble, AnEnsembleModelFileIsPublishedAtActivate) {
  Scratch dir("trainer_it_ensemble_file");
  test::write_stream(dir / "stream.csv", test::synthetic_stream(kRows));
  ddcnet::NetworkShape shape;
  shape.hidden = {8};
  ddcnet::TrainOptions options;
  options.epochs = 2;
  const Dataset d = load_dataset(dir / "stream.csv", shape, options);
  options.dataset_id = d.id;
  std::atomic<bool> cancel{false};
  const TrainedModel trained = run_ensemble_training(d, shape, options, 2, cancel);
  write_model_file(trained, dir / "seed.ensemble");

  auto node_context = ddc::test::loopback_context(kEnsembleFileDomain, "trainer");
  auto node = core::make_node<TrainerNode>(
      node_context,
      core::NodeOptions{"trainer", {param("model_dir", dir / "models"), param("model_file", dir / "seed.ensemble")}});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  auto late_context = ddc::test::loopback_context(kEnsembleFileDomain, "late_controller");
  Collector<ModelMsg> models(late_context, "trainer/model", core::qos::kLatched);
  const auto model = models.wait_for([](const ModelMsg&) { return true; }, ddc::test::kDiscoveryTimeout);
  ASSERT_TRUE(model) << "the ensemble file was not published at activate";
  const std::string bytes(model->model().begin(), model->model().end());
  EXPECT_EQ(bytes, bytes_of(dir / "seed.ensemble"));
  EXPECT_EQ(model->checksum(), trained.checksum);
  EXPECT_EQ(model->dataset_id(), d.id);
  EXPECT_DOUBLE_EQ(model->test_loss(), trained.test_loss);
  EXPECT_EQ(ddcnet::deserialize_ensemble(bytes, "trainer/model").size(), 2);
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());

  // The same file with refit on cannot be activated: refit works on a single model.
  ASSERT_TRUE(node->parameters().set({{"refit.enabled", true}}).successful);
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  const core::TransitionResult refit = node->trigger(core::Transition::Activate);
  EXPECT_FALSE(refit.succeeded());
  EXPECT_NE(refit.reason.find("seed.ensemble"), std::string::npos) << refit.reason;
  EXPECT_NE(refit.reason.find("refit of an ensemble is not supported"), std::string::npos) << refit.reason;
}

TEST(TrainerEnsemble, RefitWithAnEnsembleFailsConfigureNamingBothParameters) {
  Scratch dir("trainer_it_ensemble_refit");
  auto node_context = ddc::test::loopback_context(kEnsembleRefitDomain, "trainer");
  auto node = core::make_node<TrainerNode>(
      node_context, core::NodeOptions{"trainer",
                                      {param("model_dir", dir / "models"), param("ensemble_members", std::int64_t{3}),
                                       param("refit.enabled", true)}});
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_FALSE(r.succeeded());
  EXPECT_NE(r.reason.find("refit.enabled"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("ensemble_members = 3"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("refit of an ensemble is not supported"), std::string::npos) << r.reason;
  EXPECT_EQ(node->state(), core::State::Unconfigured);
  // One member with refit is the existing refit configuration.
  ASSERT_TRUE(node->parameters().set({{"ensemble_members", std::int64_t{1}}}).successful);
  EXPECT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  // Out of range is refused by the declaration.
  EXPECT_FALSE(node->parameters().set({{"ensemble_members", std::int64_t{11}}}).successful);
}

}  // namespace
}  // namespace ddc::trainer
