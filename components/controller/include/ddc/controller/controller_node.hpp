#pragma once
/// @file
/// controller: the velocity controller node (DESIGN §1, §5). A thin lifecycle shell around
/// ControlLoop (controller_core):
/// - configure reads and checks every parameter (config/controller.yaml: the gains shared with
///   ddc_experiment and the node-only keys), loads model_file if set (a single-model or an
///   ensemble file, ddcnet::load_ensemble), creates the endpoints;
/// - activate starts DISARMED (unless arm_on_activate) and starts the control timer
///   (control_rate_hz, node clock), the safety timer (safety_rate_hz) and the 1 Hz diagnostics;
/// - deactivate stops the timers; cleanup, shutdown and error release everything.
///
/// Topics: in `vehicle/state`, `musashi/joint_state` (kSensor), `<node>/target` (kCommand),
/// `trainer/model` (kLatched; a single model or an ensemble, ddcnet::deserialize_ensemble — the
/// status/diagnostics "model" text then says "(ensemble of N members)"); out `musashi/joint_command` (kCommand) and `<node>/status`
/// (kSensor) per control tick, plus joint commands from the safety timer while the release ramp
/// runs. Services `<node>/e_stop` and `<node>/rearm` (Trigger). With the default node name
/// these are `controller/target`, `controller/status`, `controller/e_stop`, `controller/rearm`.
///
/// Issue 12: `<node>/status` carries the ensemble's spread and the trust gate's state
/// (spread_kmh, residual_kmh, uncertainty_kmh, trust_gate, fallback_weight); the diagnostics
/// carry them too ("trust_gate", "uncertainty_kmh", "spread_kmh", "residual_kmh",
/// "trust_closed_fraction", "adaptation"), are WARN while the gate is closed, and the log
/// says when it closes (warn) and opens (info).
///
/// Parameters `mode` and `target_kmh` apply at run time (an on-set callback: ddc without a
/// model is refused with the reason); the others are read at configure, so setting one while
/// configured is refused ("cleanup and configure again").
///
/// Mode `scheduled` (beyond the paper) explores with the Random rule along the target schedule
/// of the `schedule.*` parameters; `<node>/status` reports the schedule's target (which the
/// dataset recorder writes as the stream's target_kmh). When schedule.budget_s is over the node
/// logs "scheduled exploration: budget of … s done" and goes idle (release ramp), so a robot
/// does not keep exploring unattended; status and diagnostics then say mode idle. The `mode`
/// parameter is the operator's request and still reads "scheduled" (the node does not set its
/// own parameters from a timer: a concurrent in-process set would wait on the executor);
/// setting it again — to scheduled for another round, or to any mode — applies as usual.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ddc/controller/control_loop.hpp"
#include "ddc/controller/controller_params.hpp"
#include "ddc/core/runtime/node.hpp"

namespace ddc::controller {

class ControllerNode : public core::Node {
 public:
  ControllerNode(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~ControllerNode() override;

  CallbackReturn on_configure(State previous) override;
  CallbackReturn on_activate(State previous) override;
  CallbackReturn on_deactivate(State previous) override;
  CallbackReturn on_cleanup(State previous) override;
  CallbackReturn on_shutdown(State previous) override;
  CallbackReturn on_error(State previous) override;

 private:
  using Trigger_Request = ddc_srvs::srv::Trigger_Request;
  using Trigger_Response = ddc_srvs::srv::Trigger_Response;

  core::SetResult on_set_parameters(const std::vector<core::Parameter>& parameters);
  core::SetResult apply_parameters(const std::vector<core::Parameter>& parameters);
  void on_vehicle_state(const ddc_msgs::msg::VehicleState& msg);
  void on_joint_state(const ddc_msgs::msg::JointState& msg);
  void on_target(const ddc_msgs::msg::ControllerTarget& msg);
  void on_model(const ddc_msgs::msg::TrainerModel& msg);
  Trigger_Response on_e_stop(const Trigger_Request& request);
  Trigger_Response on_rearm(const Trigger_Request& request);
  void on_control_tick();
  void on_safety_tick();
  void publish_command(double command_deg);
  /// Logs the loop's events; refreshes the diagnostic when there were any.
  void drain_events();
  void report();
  void warn(const std::string& text);
  void stop_io();
  /// One joint command at u_min_deg, when leaving active (deactivate, shutdown, error).
  void release_pedal(const char* why);
  void release();
  double now_s() const { return static_cast<double>(now_ns()) * 1e-9; }

  core::CallbackHandle on_set_handle_;

  // Set in configure, released in cleanup.
  std::optional<ControlLoop> loop_;
  ControllerNodeParams node_params_;
  std::chrono::nanoseconds control_period_{0};
  std::chrono::nanoseconds safety_period_{0};
  std::string model_source_ = "none";  ///< where the current model came from
  std::shared_ptr<core::Publisher<ddc_msgs::msg::JointCommand>> command_pub_;
  std::shared_ptr<core::Publisher<ddc_msgs::msg::ControllerStatus>> status_pub_;
  std::shared_ptr<core::Subscription<ddc_msgs::msg::VehicleState>> vehicle_sub_;
  std::shared_ptr<core::Subscription<ddc_msgs::msg::JointState>> joint_sub_;
  std::shared_ptr<core::Subscription<ddc_msgs::msg::ControllerTarget>> target_sub_;
  std::shared_ptr<core::Subscription<ddc_msgs::msg::TrainerModel>> model_sub_;
  std::shared_ptr<core::Service<Trigger_Request, Trigger_Response>> e_stop_srv_;
  std::shared_ptr<core::Service<Trigger_Request, Trigger_Response>> rearm_srv_;
  std::uint64_t joint_states_ignored_ = 0;  ///< without joint_name, or not finite
  std::string last_rejection_ = "none";     ///< the last target/model message refused, and why

  // Set in activate, released in deactivate.
  bool running_ = false;
  std::shared_ptr<core::Timer> control_timer_;
  std::shared_ptr<core::Timer> safety_timer_;
  std::shared_ptr<core::Timer> clock_watchdog_;  ///< wall timer: a stalled sim clock is a fault
  bool clock_stalled_ = false;
  void on_clock_watchdog();
  std::shared_ptr<core::Timer> diagnostics_timer_;
  double last_solve_time_us_ = 0;
  double last_command_deg_ = 0;
  /// The last ddc tick's result (spread, trust gate), for the diagnostics; reset at activate.
  std::optional<TickResult> last_trust_;
};

}  // namespace ddc::controller
