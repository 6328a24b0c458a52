#include "ddc/controller/controller_node.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <exception>
#include <string_view>
#include <utility>

#include "ddc/core/latency_trace.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/model.hpp"

namespace ddc::controller {
namespace {

using namespace std::chrono_literals;
using Trigger_Response = ddc_srvs::srv::Trigger_Response;

constexpr auto kDiagnosticsPeriod = 1s;

std::chrono::nanoseconds period_of(double rate_hz) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(1.0 / rate_hz));
}

double seconds_of(const builtin_interfaces::msg::Time& stamp) {
  return static_cast<double>(core::from_time_msg(stamp)) * 1e-9;
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string hex64(std::uint64_t value) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(value));
  return buffer;
}

/// " (ensemble of N members)" for N > 1, "" for a single model (the model text as before).
std::string members_text(int members) {
  return members > 1 ? " (ensemble of " + std::to_string(members) + " members)" : std::string();
}

/// A TrainerModel checksum as a number: hex digits, any case, optional "0x".
std::optional<std::uint64_t> parse_hex64(std::string_view text) {
  if (text.starts_with("0x") || text.starts_with("0X")) text.remove_prefix(2);
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

Trigger_Response reply(bool success, std::string message) {
  Trigger_Response r;
  r.success(success);
  r.message(std::move(message));
  return r;
}

std::string fault_list(Faults faults) {
  if (!faults.any()) return "none";
  std::string text;
  for (std::uint32_t bit = 1; bit != 0 && bit <= faults.bits; bit <<= 1) {
    if ((faults.bits & bit) == 0) continue;
    if (!text.empty()) text += ",";
    text += fault_name(static_cast<Fault>(bit));
  }
  return text;
}

}  // namespace

ControllerNode::ControllerNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  declare_controller_parameters(parameters());
  declare_controller_node_parameters(parameters());
  on_set_handle_ = add_on_set_parameters_callback(
      [this](const std::vector<core::Parameter>& p) { return on_set_parameters(p); });
}

ControllerNode::~ControllerNode() {
  on_set_handle_.reset();  // no set may reach a node being destroyed
  stop();                  // no callback may run while the members go
  stop_io();
  release();
}

// --- parameters ------------------------------------------------------------------------------

core::SetResult ControllerNode::on_set_parameters(const std::vector<core::Parameter>& parameters) {
  // Remote sets already run on the executor (run_sync then runs inline); a local set from
  // another thread is moved onto it, so the loop is only ever touched by one thread.
  auto result = std::make_shared<core::SetResult>(core::SetResult{false, "controller busy: the set did not run"});
  const bool finished = executor().run_sync(
      [this, result, parameters] { *result = apply_parameters(parameters); }, kTransitionTimeout);
  if (!finished) return {false, "controller busy: the set did not run within " +
                                    std::to_string(kTransitionTimeout.count()) + " s"};
  return *result;
}

core::SetResult ControllerNode::apply_parameters(const std::vector<core::Parameter>& parameters) {
  const bool configured = state() == State::Inactive || state() == State::Active;
  std::optional<Mode> mode;
  std::optional<double> target_kmh;
  double target_max_kmh = get<double>("target_max_kmh");
  for (const core::Parameter& p : parameters) {
    if (p.name == "target_max_kmh") target_max_kmh = std::get<double>(p.value);
  }
  for (const core::Parameter& p : parameters) {
    if (p.name == "mode") {
      const std::string& name = std::get<std::string>(p.value);
      mode = parse_mode(name);
      if (!mode) return {false, "mode = '" + name + "': must be one of " + kModeNames};
      if (loop_) {
        if (const auto refusal = loop_->switch_refusal(*mode)) return {false, *refusal};
      }
    } else if (p.name == "target_kmh") {
      target_kmh = std::get<double>(p.value);
      if (*target_kmh > target_max_kmh) {
        return {false, "target_kmh = " + fixed(*target_kmh, 3) + ": must be <= target_max_kmh = " +
                           fixed(target_max_kmh, 3)};
      }
    } else if (configured) {
      return {false, p.name + ": read at configure; cleanup and configure again to change it"};
    }
  }
  if (loop_) {
    const double now = now_s();
    if (mode) loop_->set_mode(*mode, now);
    if (target_kmh) {
      loop_->set_target(TargetProfile::constant(*target_kmh, node_params_.target_max_kmh));
      log().info("target: constant " + fixed(*target_kmh, 2) + " km/h (parameter target_kmh)");
    }
    drain_events();
  }
  return {true, ""};
}

// --- lifecycle -------------------------------------------------------------------------------

ControllerNode::CallbackReturn ControllerNode::on_configure(State) {
  try {
    const ControllerParams params = controller_params_from(parameters());
    ControllerNodeParams node = controller_node_params_from(parameters());
    // Staleness bounds keep their wall time on a faster-than-real-time simulation (Node::timeout_scale).
    node.safety.stale_timeout_s *= timeout_scale();
    node.safety.joint_state_timeout_s *= timeout_scale();
    std::optional<ddcnet::Ensemble> model;
    std::string source = "none";
    if (!node.model_file.empty()) {
      // A single-model or an ensemble file; "path: reason" when missing or corrupt.
      model = ddcnet::load_ensemble(node.model_file);
      source = node.model_file + members_text(model->size());
    }
    try {
      loop_.emplace(params, node.safety, model, steady_ns, node.scheduled);
    } catch (const control::ControlError& e) {
      throw control::ControlError("model_file = '" + node.model_file + "': " + e.what());
    }
    if (!params.predictive.data_file.empty()) {
      // Modes spc and deepc (issue 17): "predictive.data_file = 'path': reason" when unusable.
      try {
        loop_->set_predictive_data(
            io_series(ddcnet::read_stream_csv(params.predictive.data_file), params.control_period_s()),
            params.predictive.data_file);
      } catch (const std::exception& e) {
        throw control::ControlError("predictive.data_file = '" + params.predictive.data_file + "': " + e.what());
      }
    }
    loop_->set_initial_mode(*parse_mode(node.mode));
    loop_->set_target(TargetProfile::constant(node.target_kmh, node.target_max_kmh));
    control_period_ = period_of(params.control_rate_hz);
    safety_period_ = period_of(node.safety_rate_hz);
    node_params_ = std::move(node);
    model_source_ = std::move(source);
    joint_states_ignored_ = 0;
    last_rejection_ = "none";

    command_pub_ = create_publisher<ddc_msgs::msg::JointCommand>("musashi/joint_command", core::qos::kCommand);
    status_pub_ = create_publisher<ddc_msgs::msg::ControllerStatus>("~/status", core::qos::kSensor);
    vehicle_sub_ = create_subscription<ddc_msgs::msg::VehicleState>(
        "vehicle/state", core::qos::kSensor, [this](const ddc_msgs::msg::VehicleState& m) { on_vehicle_state(m); });
    joint_sub_ = create_subscription<ddc_msgs::msg::JointState>(
        "musashi/joint_state", core::qos::kSensor, [this](const ddc_msgs::msg::JointState& m) { on_joint_state(m); });
    target_sub_ = create_subscription<ddc_msgs::msg::ControllerTarget>(
        "~/target", core::qos::kCommand, [this](const ddc_msgs::msg::ControllerTarget& m) { on_target(m); });
    model_sub_ = create_subscription<ddc_msgs::msg::TrainerModel>(
        "trainer/model", core::qos::kLatched, [this](const ddc_msgs::msg::TrainerModel& m) { on_model(m); });
    e_stop_srv_ = create_service<Trigger_Request, Trigger_Response>(
        "~/e_stop", [this](const Trigger_Request& r) { return on_e_stop(r); });
    rearm_srv_ = create_service<Trigger_Request, Trigger_Response>(
        "~/rearm", [this](const Trigger_Request& r) { return on_rearm(r); });
  } catch (const std::exception& e) {
    release();
    log().error(std::string("configure failed: ") + e.what());
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  log().info("configured: mode " + node_params_.mode + ", model " + model_source_ + ", " +
             fixed(1e9 / static_cast<double>(control_period_.count()), 1) + " Hz control, " +
             fixed(1e9 / static_cast<double>(safety_period_.count()), 1) + " Hz safety");
  return CallbackReturn::Success;
}

ControllerNode::CallbackReturn ControllerNode::on_activate(State) {
  loop_->start(now_s());
  last_trust_.reset();
  last_solve_time_us_ = 0;
  last_command_deg_ = loop_->last_command_deg();
  running_ = true;
  control_timer_ = create_timer(control_period_, [this] { on_control_tick(); });
  safety_timer_ = create_timer(safety_period_, [this] { on_safety_tick(); });
  diagnostics_timer_ = create_timer(kDiagnosticsPeriod, [this] { report(); });
  clock_stalled_ = false;
  if (use_sim_time()) {
    clock_watchdog_ = create_wall_timer(
        std::chrono::duration_cast<std::chrono::nanoseconds>(safety_period_ / timeout_scale()),
        [this] { on_clock_watchdog(); });
  }
  log().info(node_params_.safety.arm_on_activate
                 ? "activated: arms automatically once vehicle/state and joint_state are fresh (arm_on_activate)"
                 : "activated DISARMED: the pedal stays released until " + name() + "/rearm");
  drain_events();
  report();
  return CallbackReturn::Success;
}

ControllerNode::CallbackReturn ControllerNode::on_deactivate(State) {
  stop_io();
  release_pedal("deactivating");
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

ControllerNode::CallbackReturn ControllerNode::on_cleanup(State) {
  release();
  return CallbackReturn::Success;
}

ControllerNode::CallbackReturn ControllerNode::on_shutdown(State) {
  stop_io();
  release_pedal("shutting down");
  release();
  return CallbackReturn::Success;
}

ControllerNode::CallbackReturn ControllerNode::on_error(State) {
  stop_io();
  release_pedal("error");
  release();
  return CallbackReturn::Success;
}

void ControllerNode::release_pedal(const char* why) {
  // The runtime lets a node publish while it leaves active (and drops it otherwise), so a
  // controller that stops while pressing leaves the muscle adapter a released command to hold
  // instead of the last press; the adapter's rate limit ramps the ankle there.
  if (!command_pub_ || !loop_) return;
  publish_command(loop_->params().u_min_deg);
  log().info(std::string(why) + ": sent u_min = " + fixed(loop_->params().u_min_deg, 1) + " deg (pedal released)");
}

void ControllerNode::stop_io() {
  running_ = false;
  control_timer_.reset();
  safety_timer_.reset();
  clock_watchdog_.reset();
  diagnostics_timer_.reset();
}

void ControllerNode::release() {
  e_stop_srv_.reset();
  rearm_srv_.reset();
  vehicle_sub_.reset();
  joint_sub_.reset();
  target_sub_.reset();
  model_sub_.reset();
  command_pub_.reset();
  status_pub_.reset();
  loop_.reset();
}

// --- inputs ----------------------------------------------------------------------------------

void ControllerNode::on_vehicle_state(const ddc_msgs::msg::VehicleState& msg) {
  DDC_TRACE(ControllerRead, core::from_time_msg(msg.stamp()));
  if (!running_) return;
  loop_->on_vehicle_state(now_s(), seconds_of(msg.stamp()), msg.speed_kmh(), msg.valid());
  drain_events();
}

void ControllerNode::on_joint_state(const ddc_msgs::msg::JointState& msg) {
  if (!running_) return;
  std::size_t index = 0;
  if (!msg.names().empty()) {
    const auto it = std::find(msg.names().begin(), msg.names().end(), node_params_.joint_name);
    index = static_cast<std::size_t>(it - msg.names().begin());
  }
  if (index >= msg.position_deg().size() ||
      !loop_->on_joint_state(now_s(), seconds_of(msg.stamp()), msg.position_deg()[index])) {
    ++joint_states_ignored_;
  }
}

void ControllerNode::on_target(const ddc_msgs::msg::ControllerTarget& msg) {
  if (!loop_) return;
  const double start_s = seconds_of(msg.stamp());
  try {
    loop_->set_target(TargetProfile::from_message(msg.profile(), msg.values(), start_s,
                                                  loop_->target().at(start_s), node_params_.target_max_kmh));
  } catch (const std::exception& e) {
    warn(std::string("controller target rejected: ") + e.what());
    return;
  }
  std::string values;
  for (double v : msg.values()) values += (values.empty() ? "" : ", ") + fixed(v, 2);
  log().info("target: profile " + std::to_string(msg.profile()) + " [" + values + "] from t = " + fixed(start_s, 3) + " s");
}

void ControllerNode::on_model(const ddc_msgs::msg::TrainerModel& msg) {
  if (!loop_) return;
  const std::string what = "trainer/model version " + std::to_string(msg.version());
  int members = 1;
  try {
    const std::string_view bytes(reinterpret_cast<const char*>(msg.model().data()), msg.model().size());
    const std::uint64_t actual = ddcnet::fnv1a64(bytes);
    const std::optional<std::uint64_t> claimed = parse_hex64(msg.checksum());
    if (!claimed) throw ddcnet::ModelError("checksum '" + msg.checksum() + "' is not hexadecimal");
    if (*claimed != actual) {
      throw ddcnet::ModelError("checksum " + msg.checksum() + " does not match the model bytes (" + hex64(actual) + ")");
    }
    const ddcnet::Ensemble model = ddcnet::deserialize_ensemble(bytes, what);  // a model or an ensemble
    loop_->set_model(model);  // between ticks: everything runs on the executor thread
    members = model.size();
  } catch (const std::exception& e) {
    warn(what + " rejected, keeping model " + model_source_ + ": " + e.what());
    return;
  }
  model_source_ = what + members_text(members) + " (dataset '" + msg.dataset_id() + "', test loss " +
                  fixed(msg.test_loss(), 4) + ")";
  drain_events();
  report();
}

ControllerNode::Trigger_Response ControllerNode::on_e_stop(const Trigger_Request&) {
  if (!running_) return reply(true, "not active: nothing is commanded");
  loop_->e_stop(now_s());
  log().error("e-stop requested");
  drain_events();
  // The first ramp value goes out now, not at the next safety tick.
  if (const auto command = loop_->safety_tick(now_s())) publish_command(*command);
  return reply(true, "released: e-stop latched until " + name() + "/rearm");
}

ControllerNode::Trigger_Response ControllerNode::on_rearm(const Trigger_Request&) {
  if (!running_) return reply(false, "not active");
  if (const auto refusal = loop_->rearm(now_s())) {
    log().warn("re-arm refused: " + *refusal);
    return reply(false, *refusal);
  }
  drain_events();
  report();
  return reply(true, "armed in mode " + std::string(mode_name(loop_->mode())));
}

// --- timers ----------------------------------------------------------------------------------

void ControllerNode::on_control_tick() {
  if (!running_) return;
  DDC_TRACE(SolveStart, now_ns());
  const TickResult r = loop_->tick(now_s());
  DDC_TRACE(SolveEnd, now_ns());
  publish_command(r.command_deg);
  if (r.stepped) last_solve_time_us_ = r.solve_time_us;

  ddc_msgs::msg::ControllerStatus status;
  status.stamp(core::to_time_msg(now_ns()));
  status.mode(std::string(mode_name(r.mode)));
  status.target_kmh(r.target_kmh);
  status.speed_kmh(r.speed_kmh);
  status.command_deg(r.command_deg);
  status.predicted_kmh(r.predicted_kmh);
  status.loss(r.loss);
  status.solve_time_us(r.solve_time_us);
  status.spread_kmh(r.spread_kmh);
  status.residual_kmh(r.trust.residual_kmh);
  status.uncertainty_kmh(r.trust.uncertainty_kmh);
  status.trust_gate(!r.trust_enabled  ? ddc_msgs::msg::ControllerStatus_Constants::TRUST_OFF
                    : r.trust.closed ? ddc_msgs::msg::ControllerStatus_Constants::TRUST_CLOSED
                                     : ddc_msgs::msg::ControllerStatus_Constants::TRUST_OPEN);
  status.fallback_weight(r.trust.fallback_weight);
  status_pub_->publish(status);
  if (r.stepped && r.mode == Mode::kDdc) last_trust_ = r;
  drain_events();
}

void ControllerNode::on_safety_tick() {
  if (!running_) return;
  if (const auto command = loop_->safety_tick(now_s())) publish_command(*command);
  drain_events();
}

void ControllerNode::on_clock_watchdog() {
  if (!running_) return;
  const auto silence = sim_clock_silence();
  // The staleness bound in wall time (stale_timeout_s as the parameter file gives it).
  const double bound_s = node_params_.safety.stale_timeout_s / timeout_scale();
  const bool stalled = silence && std::chrono::duration<double>(*silence).count() > bound_s;
  if (stalled == clock_stalled_) return;
  clock_stalled_ = stalled;
  loop_->set_clock_stalled(stalled, now_s());
  // No sim timer runs while the clock stands still: the released command goes out now (the
  // muscle adapter's deadman, on the wall clock too, releases the pedal whatever arrives).
  if (stalled) publish_command(loop_->params().u_min_deg);
  drain_events();
}

void ControllerNode::publish_command(double command_deg) {
  ddc_msgs::msg::JointCommand command;
  command.stamp(core::to_time_msg(now_ns()));
  command.names({node_params_.joint_name});
  command.position_deg({command_deg});
  command_pub_->publish(command);
  DDC_TRACE(CommandWritten, core::from_time_msg(command.stamp()));
  last_command_deg_ = command_deg;
}

// --- diagnostics -----------------------------------------------------------------------------

void ControllerNode::drain_events() {
  if (!loop_) return;
  const std::vector<LoopEvent> events = loop_->take_events();
  for (const LoopEvent& e : events) {
    switch (e.kind) {
      case LoopEvent::Kind::kFault:
      case LoopEvent::Kind::kReleased:
        log().error(e.text);
        break;
      case LoopEvent::Kind::kFaultCleared:
      case LoopEvent::Kind::kArmed:
      case LoopEvent::Kind::kModeSwitched:
      case LoopEvent::Kind::kModel:
      case LoopEvent::Kind::kScheduleDone:
        log().info(e.text);
        break;
      case LoopEvent::Kind::kSolver:
      case LoopEvent::Kind::kTrustClosed:
        log().warn(e.text);
        break;
      case LoopEvent::Kind::kTrustOpened:
      case LoopEvent::Kind::kAdaptation:
        log().info(e.text);
        break;
    }
  }
  if (!events.empty()) report();
}

void ControllerNode::warn(const std::string& text) {
  log().warn(text);
  last_rejection_ = text;
  // Published at once (it differs from the current status); the next report() restores the
  // level of the present state and keeps the text under "last_rejection".
  set_diagnostic(core::DiagnosticLevel::Warn, text, {{"last_rejection", last_rejection_}});
}

void ControllerNode::report() {
  if (!loop_ || !running_) return;
  const Faults faults = loop_->faults();
  core::DiagnosticLevel level = core::DiagnosticLevel::Ok;
  std::string message;
  if (faults.any()) {
    level = core::DiagnosticLevel::Error;
    message = "released: " + loop_->describe_faults();
  } else if (!loop_->armed()) {
    level = core::DiagnosticLevel::Warn;
    message = "disarmed: call " + name() + "/rearm to arm";
  } else {
    message = "armed, mode " + std::string(mode_name(loop_->mode()));
  }
  // Issue 12: while ddc's trust gate is closed the command blends towards the fallback PI —
  // a degraded mode the operator should see.
  const DdcController* ddc = loop_->ddc();
  const bool gate = ddc != nullptr && ddc->trust_enabled() && loop_->mode() == Mode::kDdc;
  const bool gate_closed = gate && last_trust_ && last_trust_->trust.closed;
  if (gate_closed && level == core::DiagnosticLevel::Ok) {
    level = core::DiagnosticLevel::Warn;
    message += "; trust gate closed: blending towards the fallback PI (uncertainty " +
               fixed(last_trust_->trust.uncertainty_kmh, 3) + " km/h > " +
               fixed(ddc->params().trust.close_above_kmh, 3) + ")";
  }
  std::string trust_text = "off";
  if (gate) {
    trust_text = !last_trust_ ? "open (no step yet)"
                 : gate_closed ? "closed, fallback weight " + fixed(last_trust_->trust.fallback_weight, 2)
                               : "open, fallback weight " + fixed(last_trust_->trust.fallback_weight, 2);
  }
  const long trust_ticks = loop_->trust_ticks();
  const double now = now_s();
  const bool scheduled = loop_->mode() == Mode::kScheduled;
  const ActiveExplorer* active = loop_->mode() == Mode::kActive ? loop_->active_explorer() : nullptr;
  const std::optional<double> elapsed_s = loop_->schedule_elapsed_s(now);
  const double target_kmh = scheduled ? loop_->scheduled_explorer().current_target_kmh()
                            : active  ? active->current_target_kmh()
                                      : loop_->target().at(now);
  std::string active_text = "off";
  if (active) {
    active_text = std::to_string(active->dwells().size()) + " dwells";
    if (!active->dwells().empty()) {
      const ActiveDwell& d = active->dwells().back();
      active_text += ", at " + fixed(d.level_kmh, 2) + " km/h (spread " + fixed(d.spread_kmh, 3) + " km/h)";
    }
    active_text += elapsed_s ? ", " + fixed(*elapsed_s, 1) + " of " + fixed(loop_->params_active_budget_s(), 1) + " s"
                             : ", not started";
  }
  set_diagnostic(level, std::move(message),
                 {{"mode", std::string(mode_name(loop_->mode()))},
                  {"armed", loop_->armed() ? "true" : "false"},
                  {"fault", fault_list(faults)},
                  {"target_kmh", fixed(target_kmh, 3)},
                  {"schedule", !scheduled ? "off"
                               : elapsed_s ? fixed(*elapsed_s, 1) + " of " +
                                                 fixed(loop_->scheduled_explorer().params().schedule.budget_s, 1) + " s"
                                           : "not started"},
                  {"active", active_text},
                  {"command_deg", fixed(last_command_deg_, 3)},
                  {"last_solve_time_us", fixed(last_solve_time_us_, 1)},
                  {"model", model_source_},
                  {"trust_gate", trust_text},
                  {"uncertainty_kmh", fixed(last_trust_ ? last_trust_->trust.uncertainty_kmh : 0.0, 3)},
                  {"spread_kmh", fixed(last_trust_ ? last_trust_->spread_kmh : 0.0, 3)},
                  {"residual_kmh", fixed(last_trust_ ? last_trust_->trust.residual_kmh : 0.0, 3)},
                  {"trust_closed_fraction",
                   trust_ticks > 0 ? fixed(static_cast<double>(loop_->trust_closed_ticks()) / static_cast<double>(trust_ticks), 3)
                                   : std::string("n/a")},
                  {"adaptation", loop_->adaptation_text()},
                  {"joint_states_ignored", std::to_string(joint_states_ignored_)},
                  {"last_rejection", last_rejection_}});
}

}  // namespace ddc::controller
