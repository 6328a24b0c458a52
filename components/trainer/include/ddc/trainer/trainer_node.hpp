#pragma once
/// @file
/// trainer: a recorded stream → a DDC-Net model (DESIGN §1, §5). A thin lifecycle shell
/// around training_job.hpp.
///
/// - configure: checks the network shape and training parameters, creates model_dir (an
///   unwritable one fails, naming it), serves `~/train`.
/// - activate: with model_file set, loads that model and publishes it on `trainer/model`.
/// - `~/train` (ddc_srvs Train): validates the dataset at once (a bad one is refused with
///   the reason), refuses while a training runs, else trains in a worker thread, publishing
///   `trainer/progress` every progress_every_epochs epochs and at every state change; on
///   success writes `<model_dir>/ddcnet_<hash>_s<seed>_v<version>.model` atomically and
///   publishes it on `trainer/model` (reliable, transient-local: a controller started later
///   still gets the newest model).
/// - deactivate / cleanup / shutdown / error: the worker stops at the next epoch boundary and
///   is joined; a cancelled training writes nothing.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "ddc/core/runtime/node.hpp"
#include "ddc/trainer/training_job.hpp"

namespace ddc::trainer {

class TrainerNode : public core::Node {
 public:
  TrainerNode(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~TrainerNode() override;

  CallbackReturn on_configure(State previous) override;
  CallbackReturn on_activate(State previous) override;
  CallbackReturn on_deactivate(State previous) override;
  CallbackReturn on_cleanup(State previous) override;
  CallbackReturn on_shutdown(State previous) override;
  CallbackReturn on_error(State previous) override;

 private:
  /// Everything one training needs, copied for the worker thread.
  struct Job {
    Dataset dataset;
    ddcnet::TrainOptions options;
  };

  void declare_parameters();
  ddc_srvs::srv::Train_Response on_train(const ddc_srvs::srv::Train_Request& request);
  void run_job(const Job& job);  // worker thread
  void publish_model(const TrainedModel& trained, const std::string& dataset_id);
  void publish_progress(std::uint8_t state, const std::string& dataset_path, std::uint32_t epoch,
                        std::uint32_t epochs, double train_loss, double test_loss, double best_test_loss,
                        const std::string& message);
  void stop_worker();
  void release();

  // Set in configure, released in cleanup.
  ddcnet::NetworkShape shape_;
  ddcnet::TrainOptions defaults_;
  std::string model_dir_;
  std::string model_file_;
  int progress_every_ = 1;
  std::shared_ptr<core::Publisher<ddc_msgs::msg::TrainerProgress>> progress_publisher_;
  std::shared_ptr<core::Publisher<ddc_msgs::msg::TrainerModel>> model_publisher_;
  std::shared_ptr<core::Service<ddc_srvs::srv::Train_Request, ddc_srvs::srv::Train_Response>> train_service_;

  // The worker: started by ~/train, stopped in deactivate. running_ is true from acceptance
  // until the worker's last publication.
  std::thread worker_;
  std::atomic<bool> running_{false};
  std::atomic<bool> cancel_{false};
  std::atomic<std::uint32_t> epoch_{0};       ///< of the running job, for a refusal's reason
  std::string running_dataset_;                ///< executor thread only
  std::uint32_t running_epochs_ = 0;           ///< executor thread only
  std::atomic<std::uint32_t> version_{0};      ///< of the last model published
};

}  // namespace ddc::trainer
