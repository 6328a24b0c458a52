#pragma once
/// @file
/// Typed access to a running ddc-drive stack over DDS, as an operator's tool sees it: lifecycle
/// and parameter services of any node, the node services (plant_sim/reset, controller/rearm,
/// dataset_recorder/record, trainer/train), and the topics a protocol measures (clock,
/// vehicle/state, musashi/joint_state, controller/status, trainer/model, diagnostics).
/// It uses nothing but what every node offers any client: no shortcut into a process.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ddc/core/lifecycle.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/core/runtime/service.hpp"

namespace ddc::stack_experiment {

/// A node refused a request, did not answer, or the stack is not in the state asked for. The
/// message names the node or service and the reason it gave.
class StackError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One 50 Hz vehicle/state sample with the ankle measurement and command in force at its stamp.
struct Frame {
  double time_s = 0;       ///< sim time of the sample [s]
  double speed_kmh = 0;
  double ankle_deg = 0;    ///< latest musashi/joint_state position at or before time_s
  double command_deg = 0;  ///< latest musashi/joint_command position at or before time_s
};

/// One controller/status sample (one per control tick).
struct Tick {
  double time_s = 0;
  std::string mode;
  double target_kmh = 0;
  double speed_kmh = 0;
  double command_deg = 0;
  double solve_time_us = 0;
};

/// The newest trainer/model sample.
struct ModelInfo {
  std::uint32_t version = 0;
  std::string dataset_id;
  double test_loss = 0;
  std::string bytes;  ///< the model (or ensemble) file as published
};

class StackClient {
 public:
  /// Creates every client and subscription at once, so that their discovery overlaps.
  /// @p timeout bounds each request (discovery included).
  StackClient(std::shared_ptr<core::Context> context, std::vector<std::string> node_names,
              std::chrono::nanoseconds timeout);
  ~StackClient();
  StackClient(const StackClient&) = delete;
  StackClient& operator=(const StackClient&) = delete;

  core::State get_state(const std::string& node);
  /// Runs @p transition; @throws StackError with the node's reason when it fails.
  void change_state(const std::string& node, core::Transition transition);
  /// Waits until every node of the constructor's list is active. @throws StackError naming the
  /// nodes that are not (and their states) after @p timeout.
  void wait_all_active(std::chrono::nanoseconds timeout);
  /// Atomic set; @throws StackError with the node's reason when it is refused.
  void set_parameters(const std::string& node, const std::vector<core::Parameter>& parameters);
  /// The current value of @p name on @p node. @throws StackError when it is not declared.
  core::ParameterValue get_parameter(const std::string& node, const std::string& name);
  /// Deactivates and cleans up @p node, sets @p parameters, configures and activates it again:
  /// how parameters that are read at configure change on a running node.
  void reconfigure(const std::string& node, const std::vector<core::Parameter>& parameters);
  /// Calls a ddc_srvs/Trigger service ("controller/rearm"); @throws StackError unless it succeeds.
  /// @return its message.
  std::string trigger(const std::string& service);
  /// dataset_recorder/record: "start" | "stop" | "split". @return the session directory.
  std::string record(const std::string& recorder, const std::string& command);
  /// trainer/train; @throws StackError when it is not accepted.
  void train(const std::string& trainer, const std::string& dataset_path, std::uint64_t seed, std::uint32_t epochs);

  /// Latest `clock` [s]; nullopt before the first sample.
  std::optional<double> sim_time_s() const;
  /// Blocks until `clock` reaches @p t_s. @throws StackError when the clock does not advance
  /// for @p stall_timeout of wall time (plant_sim gone or inactive).
  void wait_sim_time(double t_s, std::chrono::nanoseconds stall_timeout) const;

  std::optional<ModelInfo> latest_model() const;
  /// The value of @p key in @p node's newest diagnostic status ("" before any; "message" is the
  /// status message).
  std::string diagnostic_value(const std::string& node, const std::string& key) const;
  /// Every key of @p node's newest diagnostic status, as "key=value, …" ("" before any): for
  /// failure messages.
  std::string diagnostics_text(const std::string& node) const;
  /// Every distinct "fault" value other than "none" that @p node's diagnostics reported since
  /// the last clear_faults(), in order (a controller's latched faults show here even when they
  /// have cleared by the time anyone looks).
  std::vector<std::string> faults(const std::string& node) const;
  void clear_faults(const std::string& node);

  /// Frames and ticks stamped in [from_s, to_s] of sim time, from what has been received (the
  /// buffers hold the last kBufferSeconds of sim time).
  std::vector<Frame> frames(double from_s, double to_s) const;
  std::vector<Tick> ticks(double from_s, double to_s) const;

  /// Samples older than this much sim time before the newest are dropped.
  static constexpr double kBufferSeconds = 600.0;

 private:
  struct Topics;
  template <class Req, class Rep>
  core::Client<Req, Rep>& client(const std::string& service);

  std::shared_ptr<core::Context> context_;
  std::vector<std::string> nodes_;
  std::chrono::nanoseconds timeout_;
  std::map<std::string, std::shared_ptr<void>> clients_;  // by "service|type"
  std::unique_ptr<Topics> topics_;
};

}  // namespace ddc::stack_experiment
