#include "ddc/trainer/trainer_node.hpp"

#include <cmath>
#include <exception>
#include <filesystem>
#include <limits>
#include <utility>

#include "ddc/core/runtime/convert.hpp"

namespace ddc::trainer {
namespace {

using core::ParameterSpec;
using TrainRequest = ddc_srvs::srv::Train_Request;
using TrainResponse = ddc_srvs::srv::Train_Response;
namespace Progress = ddc_msgs::msg::TrainerProgress_Constants;

TrainResponse reply(const TrainRequest& request, bool accepted, std::string reason) {
  TrainResponse r;
  r.id(request.id());
  r.accepted(accepted);
  r.reason(std::move(reason));
  return r;
}

}  // namespace

TrainerNode::TrainerNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  declare_parameters();
}

TrainerNode::~TrainerNode() {
  stop();  // no callback may run while the members go
  stop_worker();
}

void TrainerNode::declare_parameters() {
  declare<std::string>(ParameterSpec("model_dir", "directory the trained model files are written to (created if "
                                                  "missing)"),
                       "models");
  declare<std::string>(ParameterSpec("model_file", "model file loaded and published on trainer/model at activate; "
                                                   "'' = none"),
                       "");
  declare<std::int64_t>(ParameterSpec("horizon", "prediction horizon N [control ticks]").integer_range_of(1, 1000), 30);
  declare<std::vector<std::int64_t>>(
      ParameterSpec("hidden", "hidden layer widths (each linear, batch norm, sigmoid) [units]")
          .integer_range_of(1, 100000),
      {80, 50, 20});
  declare<std::int64_t>(ParameterSpec("epochs", "training epochs when a request says 0 [epochs]")
                            .integer_range_of(1, 1000000),
                        100);
  declare<std::int64_t>(ParameterSpec("seed", "initialization and shuffling seed when a request says 0")
                            .integer_range_of(1, std::numeric_limits<std::int64_t>::max()),
                        1);
  declare<std::int64_t>(ParameterSpec("batch_size", "windows per Adam step [windows]").integer_range_of(2, 1000000),
                        32);
  declare<double>(ParameterSpec("learning_rate", "Adam step size").range(1e-9, 1.0), 3e-3);
  declare<double>(ParameterSpec("test_fraction", "newest fraction of the windows held out as the test set")
                      .range(0.01, 0.99),
                  0.2);
  declare<std::int64_t>(ParameterSpec("progress_every_epochs", "trainer/progress every this many epochs [epochs]")
                            .integer_range_of(1, 1000000),
                        1);
}

TrainerNode::CallbackReturn TrainerNode::on_configure(State) {
  try {
    ddcnet::NetworkShape shape;
    shape.horizon = static_cast<int>(get<std::int64_t>("horizon"));
    shape.hidden.clear();
    for (const std::int64_t width : get<std::vector<std::int64_t>>("hidden")) shape.hidden.push_back(static_cast<int>(width));
    if (shape.hidden.empty()) throw TrainerError("hidden = []: needs at least one hidden layer");
    try {
      shape.validate();
    } catch (const ddcnet::DdcNetError& e) {
      throw TrainerError(std::string("horizon/hidden: ") + e.what());
    }
    ddcnet::TrainOptions defaults;
    defaults.epochs = static_cast<int>(get<std::int64_t>("epochs"));
    defaults.seed = static_cast<std::uint64_t>(get<std::int64_t>("seed"));
    defaults.batch_size = static_cast<int>(get<std::int64_t>("batch_size"));
    defaults.learning_rate = get<double>("learning_rate");
    defaults.test_fraction = get<double>("test_fraction");
    const std::string model_dir = get<std::string>("model_dir");
    check_model_dir(model_dir);
    const std::string model_file = get<std::string>("model_file");
    std::error_code ec;
    if (!model_file.empty() && !std::filesystem::is_regular_file(model_file, ec)) {
      throw TrainerError("model_file = '" + model_file + "': no such file");
    }
    shape_ = std::move(shape);
    defaults_ = defaults;
    model_dir_ = model_dir;
    model_file_ = model_file;
    progress_every_ = static_cast<int>(get<std::int64_t>("progress_every_epochs"));
    progress_publisher_ = create_publisher<ddc_msgs::msg::TrainerProgress>("trainer/progress", core::qos::kEvent);
    model_publisher_ = create_publisher<ddc_msgs::msg::TrainerModel>("trainer/model", core::qos::kLatched);
    train_service_ = create_service<TrainRequest, TrainResponse>(
        "~/train", [this](const TrainRequest& r) { return on_train(r); });
  } catch (const std::exception& e) {
    release();
    log().error(std::string("configure failed: ") + e.what());
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  log().info("configured: models go to " + model_dir_);
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

TrainerNode::CallbackReturn TrainerNode::on_activate(State) {
  if (!model_file_.empty()) {
    try {
      const ddcnet::Model model = ddcnet::load_model(model_file_);
      TrainedModel loaded{model, ddcnet::serialize_model(model), {}, model.metadata().test_loss,
                          model.metadata().best_epoch, model.metadata().epochs};
      loaded.checksum = checksum_hex(loaded.bytes);
      publish_model(loaded, model.metadata().dataset_id);
      log().info("published " + model_file_ + " as trainer/model version " + std::to_string(version_.load()));
    } catch (const std::exception& e) {
      log().error(std::string("activate failed: ") + e.what());
      set_transition_reason(e.what());
      return CallbackReturn::Failure;
    }
  }
  publish_progress(Progress::STATE_IDLE, "", 0, 0, 0, 0, 0, "ready");
  set_diagnostic(core::DiagnosticLevel::Ok, "idle", {{"models_published", std::to_string(version_.load())}});
  return CallbackReturn::Success;
}

TrainerNode::CallbackReturn TrainerNode::on_deactivate(State) {
  stop_worker();
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

TrainerNode::CallbackReturn TrainerNode::on_cleanup(State) {
  release();
  return CallbackReturn::Success;
}

TrainerNode::CallbackReturn TrainerNode::on_shutdown(State) {
  stop_worker();
  release();
  return CallbackReturn::Success;
}

TrainerNode::CallbackReturn TrainerNode::on_error(State) {
  stop_worker();
  release();
  return CallbackReturn::Success;
}

void TrainerNode::stop_worker() {
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
  cancel_ = false;
  running_ = false;
}

void TrainerNode::release() {
  train_service_.reset();
  progress_publisher_.reset();
  model_publisher_.reset();
}

TrainResponse TrainerNode::on_train(const TrainRequest& request) {
  if (state() != core::State::Active) return reply(request, false, "the trainer is not active");
  if (running_) {
    return reply(request, false,
                 "a training is already running (" + running_dataset_ + ", epoch " + std::to_string(epoch_.load()) +
                     " of " + std::to_string(running_epochs_) + ")");
  }
  Job job;
  job.options = defaults_;
  if (request.seed() != 0) job.options.seed = request.seed();
  if (request.epochs() != 0) job.options.epochs = static_cast<int>(request.epochs());
  try {
    job.dataset = load_dataset(request.dataset_path(), shape_, job.options);
  } catch (const DatasetError& e) {
    log().warn(std::string("train refused: ") + e.what());
    return reply(request, false, e.what());
  }
  if (job.dataset.dropped_torn_line) log().warn(job.dataset.path + ": ignored a torn last line");
  job.options.dataset_id = job.dataset.id;
  job.options.created_utc = utc_text(now_ns());

  if (worker_.joinable()) worker_.join();  // the previous job has finished (running_ is false)
  running_ = true;
  cancel_ = false;
  epoch_ = 0;
  running_dataset_ = job.dataset.path;
  running_epochs_ = static_cast<std::uint32_t>(job.options.epochs);
  publish_progress(Progress::STATE_TRAINING, job.dataset.path, 0, running_epochs_, 0, 0, 0,
                   "training on " + job.dataset.id);
  set_diagnostic(core::DiagnosticLevel::Ok, "training", {{"dataset", job.dataset.path}});
  log().info("training on " + job.dataset.path + " (" + std::to_string(job.dataset.rows.size()) + " rows, seed " +
             std::to_string(job.options.seed) + ", " + std::to_string(job.options.epochs) + " epochs)");
  worker_ = std::thread([this, job = std::move(job)] { run_job(job); });
  return reply(request, true, "");
}

void TrainerNode::run_job(const Job& job) {
  const auto epochs = static_cast<std::uint32_t>(job.options.epochs);
  const std::string& path = job.dataset.path;
  double best = std::numeric_limits<double>::infinity();
  try {
    TrainedModel trained = run_training(job.dataset, shape_, job.options, cancel_, [&](const ddcnet::EpochReport& r) {
      epoch_ = static_cast<std::uint32_t>(r.epoch);
      if (r.test_loss < best) best = r.test_loss;
      if (r.epoch % progress_every_ == 0 || r.epoch == job.options.epochs) {
        publish_progress(Progress::STATE_TRAINING, path, epoch_, epochs, r.train_loss, r.test_loss, best, "");
      }
    });
    const std::uint32_t version = version_.load() + 1;
    const std::string file =
        (std::filesystem::path(model_dir_) / model_file_name(job.dataset.id, job.options.seed, version)).string();
    write_model_file(trained, file);
    publish_model(trained, job.dataset.id);
    publish_progress(Progress::STATE_DONE, path, epoch_, epochs, 0, trained.test_loss, trained.test_loss,
                     "model written to " + file);
    set_diagnostic(core::DiagnosticLevel::Ok, "idle",
                   {{"models_published", std::to_string(version_.load())}, {"last_model", file}});
    log().info("model v" + std::to_string(version_.load()) + " written to " + file + " (test loss " +
               std::to_string(trained.test_loss) + ", best epoch " + std::to_string(trained.best_epoch) + ")");
  } catch (const TrainingCancelled& e) {
    publish_progress(Progress::STATE_FAILED, path, epoch_, epochs, 0, 0, best, e.what());
    log().info(std::string("training ") + e.what());
  } catch (const std::exception& e) {
    publish_progress(Progress::STATE_FAILED, path, epoch_, epochs, 0, 0, best, e.what());
    set_diagnostic(core::DiagnosticLevel::Error, std::string("training failed: ") + e.what());
    log().error(std::string("training failed: ") + e.what());
  }
  running_ = false;
}

void TrainerNode::publish_model(const TrainedModel& trained, const std::string& dataset_id) {
  ddc_msgs::msg::TrainerModel m;
  m.version(version_.load() + 1);
  m.dataset_id(dataset_id);
  m.test_loss(trained.test_loss);
  m.checksum(trained.checksum);
  m.model(std::vector<std::uint8_t>(trained.bytes.begin(), trained.bytes.end()));
  if (model_publisher_ && model_publisher_->publish(m)) version_ = m.version();
}

void TrainerNode::publish_progress(std::uint8_t state, const std::string& dataset_path, std::uint32_t epoch,
                                   std::uint32_t epochs, double train_loss, double test_loss, double best_test_loss,
                                   const std::string& message) {
  if (!progress_publisher_) return;
  ddc_msgs::msg::TrainerProgress p;
  p.stamp(now());
  p.state(state);
  p.dataset_path(dataset_path);
  p.epoch(epoch);
  p.epochs(epochs);
  p.train_loss(train_loss);
  p.test_loss(test_loss);
  p.best_test_loss(std::isfinite(best_test_loss) ? best_test_loss : 0.0);
  p.message(message);
  progress_publisher_->publish(p);
}

}  // namespace ddc::trainer
