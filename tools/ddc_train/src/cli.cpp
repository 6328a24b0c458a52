#include "ddc/ddc_train/cli.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/stream.hpp"
#include "ddc/ddcnet/train.hpp"
#include "ddc/trainer/training_job.hpp"

namespace ddc::ddc_train {
namespace {

constexpr const char* kUsage =
    "usage: ddc_train --dataset STREAM.csv --out MODEL [--seed S] [--epochs E] [--batch-size B] "
    "[--learning-rate|--lr LR]";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Options {
  std::string dataset;
  std::string out;
  ddcnet::TrainOptions train;
};

template <typename T>
T parse_number(const std::string& flag, const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw UsageError(flag + " = '" + text + "': not a valid number");
  }
  return value;
}

Options parse(std::span<const std::string> args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& flag = args[i];
    if (i + 1 >= args.size()) throw UsageError(flag + ": missing value (or unknown flag)");
    const std::string& value = args[++i];
    if (flag == "--dataset") {
      o.dataset = value;
    } else if (flag == "--out") {
      o.out = value;
    } else if (flag == "--seed") {
      o.train.seed = parse_number<std::uint64_t>(flag, value);
    } else if (flag == "--epochs") {
      o.train.epochs = parse_number<int>(flag, value);
    } else if (flag == "--batch-size") {
      o.train.batch_size = parse_number<int>(flag, value);
    } else if (flag == "--learning-rate" || flag == "--lr") {
      o.train.learning_rate = parse_number<double>(flag, value);
    } else {
      throw UsageError("unknown flag " + flag);
    }
  }
  if (o.dataset.empty()) throw UsageError("--dataset is required");
  if (o.out.empty()) throw UsageError("--out is required");
  return o;
}

// File name plus a hash of the bytes, so a model names exactly the data it was fit on.
std::string dataset_id(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  std::ostringstream id;
  id << std::filesystem::path(path).filename().string() << ":fnv1a64:" << std::hex << std::setw(16)
     << std::setfill('0') << ddcnet::fnv1a64(bytes.view());
  return id.str();
}

}  // namespace

int run(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  Options options;
  try {
    options = parse(args);
  } catch (const UsageError& e) {
    err << "ddc_train: " << e.what() << "\n" << kUsage << "\n";
    return 2;
  }
  try {
    const auto start = std::chrono::steady_clock::now();
    const ddcnet::NetworkShape shape;
    const std::vector<ddcnet::StreamRow> stream =
        ddcnet::read_stream_csv(options.dataset, static_cast<std::size_t>(shape.horizon) + 1);
    options.train.dataset_id = dataset_id(options.dataset);
    options.train.created_utc = trainer::utc_text(std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::system_clock::now().time_since_epoch()).count());
    const int epochs = options.train.epochs;
    const ddcnet::TrainResult result =
        ddcnet::train(stream, shape, options.train, [&](const ddcnet::EpochReport& r) {
          out << "epoch " << std::setw(4) << r.epoch << "/" << epochs << "  train "
              << std::scientific << std::setprecision(4) << r.train_loss << "  test " << r.test_loss
              << (r.best ? "  *" : "") << std::defaultfloat << "\n";
        });
    ddcnet::save_model(result.model, options.out);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double rmse_kmh =
        std::sqrt(result.best_test_loss) * result.model.standardization().output_std;
    out << "windows " << result.train_windows + result.test_windows << " (train "
        << result.train_windows << ", test " << result.test_windows << " = newest)\n"
        << "best epoch " << result.best_epoch << ", test loss " << std::setprecision(6)
        << result.best_test_loss << " (standardized MSE; RMSE " << std::setprecision(4) << rmse_kmh
        << " km/h)\n"
        << "time " << std::setprecision(3) << seconds << " s\n"
        << "model written to " << options.out << "\n";
    return 0;
  } catch (const std::exception& e) {
    err << "ddc_train: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace ddc::ddc_train
