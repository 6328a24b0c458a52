#pragma once
// Helpers for the adapter integration tests: loopback contexts, sample collectors, bounded waits.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/parameters.hpp"
#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"

namespace ddc::test {

using namespace std::chrono_literals;

/// Discovery on a loaded 2-core machine can take seconds (DESIGN notes: outliers of ~3 s).
inline constexpr auto kDiscoveryTimeout = 10s;
inline constexpr auto kSampleTimeout = 5s;

template <class Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = kSampleTimeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

/// A fresh directory under the temp dir, per test process (ctest runs tests in parallel),
/// removed with everything in it when the test ends.
class Scratch {
 public:
  explicit Scratch(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// A parameter override for NodeOptions (source "test", as a --param would be "command line").
inline core::ParameterOverride param(std::string name, core::ParameterValue value) {
  return {core::Parameter{std::move(name), std::move(value)}, "test"};
}

/// A participant on loopback UDP only, on @p domain.
inline std::shared_ptr<core::Context> loopback_context(int domain, const std::string& name) {
  core::ContextOptions o;
  o.domain_id = domain;
  o.name = name;
  o.transport = core::Transport::UdpLoopback;
  return core::Context::create(o);
}

/// Collects every sample of T on a topic (DDS listener thread).
template <class T>
class Collector {
 public:
  Collector(std::shared_ptr<core::Context> context, const std::string& topic, const core::QosProfile& qos)
      : subscription_(std::move(context), core::dds_topic_name(topic), qos, [this](const T& m) {
          std::lock_guard lock(mutex_);
          samples_.push_back(m);
        }) {}
  std::vector<T> samples() {
    std::lock_guard lock(mutex_);
    return samples_;
  }
  std::size_t size() {
    std::lock_guard lock(mutex_);
    return samples_.size();
  }
  void clear() {
    std::lock_guard lock(mutex_);
    samples_.clear();
  }
  /// Waits until some sample satisfies @p match; returns it.
  std::optional<T> wait_for(const std::function<bool(const T&)>& match, std::chrono::milliseconds timeout = kSampleTimeout) {
    std::optional<T> found;
    eventually(
        [&] {
          std::lock_guard lock(mutex_);
          for (const T& s : samples_) {
            if (match(s)) {
              found = s;
              return true;
            }
          }
          return false;
        },
        timeout);
    return found;
  }
  bool wait_matched(std::chrono::milliseconds timeout = kDiscoveryTimeout) {
    return eventually([&] { return subscription_.matched_publishers() > 0; }, timeout);
  }

 private:
  std::mutex mutex_;
  std::vector<T> samples_;
  core::Subscription<T> subscription_;
};

/// The whole content of the file at @p path ("" if it cannot be read).
inline std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The paths of the entries of directory @p dir, in directory order.
inline std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().string());
  return out;
}

/// The value of @p key in a diagnostic status, or "".
template <class Status>
std::string diagnostic_value(const Status& status, const std::string& key) {
  for (const auto& kv : status.values()) {
    if (kv.key() == key) return kv.value();
  }
  return "";
}

}  // namespace ddc::test
