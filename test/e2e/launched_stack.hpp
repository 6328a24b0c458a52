#pragma once
// The launched stack of the e2e tests (test_bringup.cpp, test_faults.cpp,
// test_secure_bringup.cpp): `ddc_launch bringup/sim.launch.yaml` (or another launch file) on its
// own domain and CAN port, loopback-only DDS, logs and data in a scratch directory; the
// heartbeats on `bond` (pid and incarnation of every node).
#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/core/runtime/qos.hpp"
#include "process.hpp"

namespace ddc::e2e {

inline const std::vector<std::string> kStackNodes = {"plant_sim",        "vehicle_can_adapter", "muscle_actuator_adapter",
                                                     "dataset_recorder", "trainer",             "controller"};

inline std::string source_path(const std::string& path) { return std::string(DDC_SOURCE_DIR) + "/" + path; }

/// `ddc_launch LAUNCH_FILE real_time_factor:=F` on @p domain (can_port 7000 + domain), by
/// default bringup/sim.launch.yaml (@p launch_file is relative to the project root), with the
/// Fast DDS profile @p dds_profile (default: loopback-only UDP).
class LaunchedStack {
 public:
  LaunchedStack(int domain, const std::filesystem::path& scratch, double real_time_factor,
                std::vector<std::string> extra_args = {},
                const std::string& launch_file = "bringup/sim.launch.yaml",
                const std::string& dds_profile = DDC_UDP_LOOPBACK_PROFILE) {
    test::use_loopback_domain(domain);
    // The Fast DDS profile of the launched processes and of this process's later participants.
    setenv("FASTRTPS_DEFAULT_PROFILES_FILE", dds_profile.c_str(), 1);
    // The parameter files name config/… relative to the project root; children inherit it.
    std::filesystem::current_path(DDC_SOURCE_DIR);
    std::vector<std::string> args{"DDC_LOG_DIR=" + (scratch / "log").string(), DDC_LAUNCH_BINARY,
                                  source_path(launch_file),
                                  "real_time_factor:=" + std::to_string(real_time_factor),
                                  "domain_id:=" + std::to_string(domain), "data_dir:=" + (scratch / "data").string(),
                                  "can_port:=" + std::to_string(7000 + domain),
                                  "foxglove_port:=" + std::to_string(8765 + domain)};
    for (std::string& a : extra_args) args.push_back(std::move(a));
    launcher_ = std::make_unique<test::ChildProcess>("/usr/bin/env", args);
  }
  ~LaunchedStack() {
    if (launcher_) {
      launcher_->signal(SIGINT);
      launcher_->wait(std::chrono::seconds(30));
    }
  }
  LaunchedStack(const LaunchedStack&) = delete;
  LaunchedStack& operator=(const LaunchedStack&) = delete;

  /// SIGINT; the launcher's exit status and output.
  test::Finished stop() {
    launcher_->signal(SIGINT);
    test::Finished f = launcher_->wait(std::chrono::seconds(30));
    launcher_.reset();
    return f;
  }
  std::string output() const { return launcher_ ? launcher_->output() : ""; }

 private:
  std::unique_ptr<test::ChildProcess> launcher_;
};

/// The newest heartbeat of each node on `bond`: its pid and incarnation.
class Bonds {
 public:
  explicit Bonds(std::shared_ptr<core::Context> context)
      : sub_(std::move(context), core::dds_topic_name("bond"), core::qos::kSensor.with_depth(100),
             [this](const ddc_msgs::msg::Heartbeat& h) {
               std::lock_guard lock(mutex_);
               latest_[h.node_name()] = h;
             }) {}
  std::optional<ddc_msgs::msg::Heartbeat> of(const std::string& node) const {
    std::lock_guard lock(mutex_);
    const auto it = latest_.find(node);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }
  /// node → incarnation of its newest heartbeat.
  std::map<std::string, std::string> incarnations() const {
    std::lock_guard lock(mutex_);
    std::map<std::string, std::string> out;
    for (const auto& [node, h] : latest_) out[node] = std::to_string(h.incarnation()) + "/pid " + std::to_string(h.pid());
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, ddc_msgs::msg::Heartbeat> latest_;
  core::Subscription<ddc_msgs::msg::Heartbeat> sub_;
};

inline std::shared_ptr<core::Context> probe_context(int domain, const std::string& name) {
  core::ContextOptions o;
  o.domain_id = domain;
  o.name = name;
  return core::Context::create(o);
}

}  // namespace ddc::e2e
