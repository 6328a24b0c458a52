#include "ddc/lifecycle_manager/lifecycle_manager_node.hpp"

#include <algorithm>
#include <future>
#include <sstream>
#include <utility>

#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/service.hpp"

namespace ddc::lifecycle_manager {

namespace {

namespace srv = ddc_srvs::srv;
using namespace std::chrono_literals;

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

/// How long to wait for a `transition_event` with the reason when a change_state reply has none.
constexpr auto kReasonEventWait = 1s;
/// `bond` reader depth: keyless topic shared by every node, so deep enough for one burst of all.
constexpr core::QosProfile kBondReaderQos = core::qos::kSensor.with_depth(100);

State goal_of(Command command) {
  switch (command) {
    case Command::Startup:
    case Command::Resume: return State::Active;
    case Command::Pause: return State::Inactive;
    case Command::Reset: return State::Unconfigured;
    case Command::Shutdown: return State::Finalized;
  }
  return State::Unknown;
}

}  // namespace

/// NodeDriver over `<node>/get_state`, `change_state`, `set_parameters_atomically`, with the
/// reason of a failed transition taken from `<node>/transition_event` when the reply has none.
class LifecycleManagerNode::DdsDriver : public NodeDriver {
 public:
  DdsDriver(const std::shared_ptr<core::Context>& context, const std::vector<std::string>& nodes,
            std::chrono::nanoseconds timeout, std::function<void(const std::string&)> warn)
      : context_(context), timeout_(timeout), warn_(std::move(warn)) {
    for (const std::string& node : nodes) make_clients(node, context);
  }
  ~DdsDriver() override {
    for (auto& [name, c] : clients_) c.events.reset();  // no event callback after this
  }

  std::optional<State> get_state(const std::string& node, std::string& error) override {
    if (!reach(node, error)) return std::nullopt;
    try {
      const auto reply = clients(node).get_state->call(srv::GetState_Request(), timeout_);
      return static_cast<State>(reply.current_state().id());
    } catch (const std::exception& e) {
      error = e.what();
      return std::nullopt;
    }
  }

  TransitionOutcome change_state(const std::string& node, Transition transition) override {
    TransitionOutcome outcome;
    std::uint64_t events_before = 0;
    {
      std::lock_guard lock(mutex_);
      events_before = reasons_[node].count;
    }
    try {
      srv::ChangeState_Request request;
      request.transition().id(static_cast<std::uint8_t>(transition));
      const auto reply = clients(node).change_state->call(request, timeout_);
      outcome.success = reply.success();
      outcome.state = static_cast<State>(reply.current_state().id());
      outcome.reason = reply.reason();
    } catch (const std::exception& e) {
      outcome.reason = e.what();
      return outcome;
    }
    if (!outcome.success && outcome.reason.empty()) {
      std::unique_lock lock(mutex_);
      if (changed_.wait_for(lock, kReasonEventWait, [&] { return reasons_[node].count != events_before; })) {
        outcome.reason = reasons_[node].text + " (from its transition_event)";
      }
    }
    if (!outcome.success) outcome.reason += " (now " + std::string(core::label(outcome.state)) + ")";
    return outcome;
  }

  std::string set_parameters(const std::string& node, const std::vector<core::Parameter>& parameters) override {
    try {
      srv::SetParametersAtomically_Request request;
      std::vector<rcl_interfaces::msg::Parameter> msgs;
      for (const core::Parameter& p : parameters) msgs.push_back(core::to_msg(p));
      request.parameters(msgs);
      const auto reply = clients(node).set_parameters->call(request, timeout_);
      if (reply.result().successful()) return "";
      return reply.result().reason().empty() ? "rejected without a reason" : reply.result().reason();
    } catch (const std::exception& e) {
      return e.what();
    }
  }

 private:
  struct Clients {
    std::unique_ptr<core::Client<srv::GetState_Request, srv::GetState_Response>> get_state;
    std::unique_ptr<core::Client<srv::ChangeState_Request, srv::ChangeState_Response>> change_state;
    std::unique_ptr<core::Client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>>
        set_parameters;
    std::unique_ptr<core::Subscription<ddc_msgs::msg::TransitionEvent>> events;
  };
  struct Reason {
    std::string text;
    std::uint64_t count = 0;
  };
  Clients& clients(const std::string& node) {
    const auto it = clients_.find(node);
    if (it == clients_.end()) throw std::runtime_error("node '" + node + "' is not in node_names");
    return it->second;
  }

  void make_clients(const std::string& node, const std::shared_ptr<core::Context>& context) {
    {
      const auto old = clients_.find(node);
      if (old != clients_.end()) old->second.events.reset();  // its callback is done before the swap
    }
    Clients& c = clients_[node];
    c.get_state = std::make_unique<core::Client<srv::GetState_Request, srv::GetState_Response>>(context, node + "/get_state");
    c.change_state =
        std::make_unique<core::Client<srv::ChangeState_Request, srv::ChangeState_Response>>(context, node + "/change_state");
    c.set_parameters = std::make_unique<
        core::Client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>>(
        context, node + "/set_parameters_atomically");
    c.events = std::make_unique<core::Subscription<ddc_msgs::msg::TransitionEvent>>(
        context, core::dds_topic_name(node + "/transition_event"), core::qos::kEvent,
        [this, node](const ddc_msgs::msg::TransitionEvent& e) {
          if (e.reason().empty()) return;
          {
            std::lock_guard lock(mutex_);
            Reason& r = reasons_[node];
            r.text = e.reason();
            ++r.count;
          }
          changed_.notify_all();
        });
  }

  /// Waits up to the timeout for @p node's services. With DDS-Security on, a participant pair
  /// whose PKI-DH handshake stalls never matches (Fast DDS 2.9.1; a new participant of the same
  /// identity does, see the README): when the services stay unseen for kRenewAfter, this node's
  /// clients move to a fresh participant, up to kMaxRenewals times within the timeout.
  bool reach(const std::string& node, std::string& error) {
    const auto deadline = std::chrono::steady_clock::now() + timeout_;
    const bool secure = context_->enclave().has_value();
    for (int renewals = 0;; ++renewals) {
      const auto remaining = deadline - std::chrono::steady_clock::now();
      const bool may_renew = secure && renewals < kMaxRenewals;
      const auto wait = may_renew ? std::min<std::chrono::nanoseconds>(remaining, kRenewAfter) : remaining;
      if (clients(node).get_state->wait_for_service(std::max<std::chrono::nanoseconds>(wait, 0ns))) return true;
      if (!may_renew || std::chrono::steady_clock::now() >= deadline) break;
      core::ContextOptions options = context_->options();
      options.security = context_->enclave();  // the same identity, whatever the name resolves to
      try {
        renewed_.push_back(core::Context::create(options));
      } catch (const std::exception& e) {
        error = "cannot create a fresh participant to reach '" + node + "': " + e.what();
        return false;
      }
      make_clients(node, renewed_.back());
      warn_("no server for '" + node + "/get_state' within " + core::detail::seconds_text(kRenewAfter) +
            " with security on: retrying from a fresh participant (" + std::to_string(renewals + 1) + " of " +
            std::to_string(kMaxRenewals) + ")");
    }
    error = "no server for service '" + node + "/get_state' within " + core::detail::seconds_text(timeout_) +
            " (is the node running, on this ROS_DOMAIN_ID?)";
    return false;
  }

  static constexpr std::chrono::nanoseconds kRenewAfter = 10s;
  static constexpr int kMaxRenewals = 3;

  std::shared_ptr<core::Context> context_;
  std::chrono::nanoseconds timeout_;
  std::function<void(const std::string&)> warn_;
  std::vector<std::shared_ptr<core::Context>> renewed_;  // participants clients moved to (reach())
  // Built in the constructor; a node's entry is replaced only by reach(), and every call of
  // this driver runs on the manager's worker thread, so no lock.
  std::map<std::string, Clients> clients_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, Reason> reasons_;
};

LifecycleManagerNode::LifecycleManagerNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  using core::ParameterSpec;
  node_names_ = declare<std::vector<std::string>>(
      ParameterSpec("node_names", "managed nodes, in startup order (shut down in reverse)").read_only_value(), {});
  for (std::string& n : node_names_) n = normalized_node_name(n);
  declare<bool>(ParameterSpec("autostart", "configure and activate the manager (so start the managed nodes) at start")
                    .read_only_value(),
                false);
  declare<double>(ParameterSpec("bond_timeout_s", "wall time without a heartbeat after which a managed node is "
                                                  "presumed dead [s]; 0 = no bond")
                      .range(0.0, 3600.0),
                  4.0);
  declare<bool>(ParameterSpec("attempt_respawn_reconnection",
                              "bring a respawned managed node back to its state with its run-time parameters"),
                true);
  declare<double>(ParameterSpec("transition_timeout_s", "bound on each call to a managed node [s]").range(0.1, 3600.0),
                  30.0);
  if (get<bool>("autostart")) {
    // Runs once the executor starts: the same path as a launcher's configure + activate.
    executor().post([this] {
      for (const Transition t : {Transition::Configure, Transition::Activate}) {
        const core::TransitionResult r = trigger(t);
        if (!r.succeeded()) {
          log().error("autostart: " + std::string(core::label(t)) + " failed: " + r.reason);
          return;
        }
      }
    });
  }
}

LifecycleManagerNode::~LifecycleManagerNode() { teardown(); }

core::CallbackReturn LifecycleManagerNode::on_configure(State) {
  if (node_names_.empty()) {
    set_transition_reason("node_names is empty: nothing to manage");
    return CallbackReturn::Failure;
  }
  for (std::size_t i = 0; i < node_names_.size(); ++i) {
    try {
      core::validate_node_name(node_names_[i]);
    } catch (const std::exception& e) {
      set_transition_reason("node_names[" + std::to_string(i) + "] = '" + node_names_[i] + "': " + e.what());
      return CallbackReturn::Failure;
    }
    if (std::count(node_names_.begin(), node_names_.end(), node_names_[i]) > 1) {
      set_transition_reason("node_names: '" + node_names_[i] + "' is listed twice");
      return CallbackReturn::Failure;
    }
  }
  bond_timeout_ = seconds(get<double>("bond_timeout_s"));
  transition_timeout_ = seconds(get<double>("transition_timeout_s"));
  attempt_respawn_reconnection_ = get<bool>("attempt_respawn_reconnection");
  {
    std::lock_guard lock(mutex_);
    bonds_.emplace(node_names_, bond_timeout_);
    problems_.clear();
    jobs_.clear();
    system_active_ = false;
    for (const std::string& n : node_names_) expected_[n] = State::Unconfigured;
  }
  driver_ = std::make_unique<DdsDriver>(context().shared_from_this(), node_names_, transition_timeout_,
                                        [this](const std::string& line) { log().warn(line); });
  sequencer_ = std::make_unique<Sequencer>(node_names_, *driver_, [this](const std::string& line) { log().info(line); });

  worker_ = std::jthread([this](std::stop_token stop) {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        if (!jobs_changed_.wait(lock, stop, [&] { return !jobs_.empty(); })) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job.run();
    }
  });
  if (bond_timeout_.count() > 0) {
    const auto period = std::clamp<std::chrono::nanoseconds>(bond_timeout_ / 4, 10ms, 100ms);
    monitor_ = std::jthread([this, period](std::stop_token stop) {
      std::mutex sleep_mutex;
      std::condition_variable_any wake;
      std::unique_lock sleep_lock(sleep_mutex);
      while (!wake.wait_for(sleep_lock, stop, period, [] { return false; }) && !stop.stop_requested()) {
        std::vector<BondMonitor::Event> events;
        {
          std::lock_guard lock(mutex_);
          events = bonds_->check(BondMonitor::Clock::now());
        }
        handle(events);
      }
    });
  }

  auto& ctx = context();
  const auto shared = ctx.shared_from_this();
  endpoints_.push_back(std::make_shared<core::Subscription<ddc_msgs::msg::Heartbeat>>(
      shared, core::dds_topic_name("bond"), kBondReaderQos, [this](const ddc_msgs::msg::Heartbeat& beat) {
        std::vector<BondMonitor::Event> events;
        {
          std::lock_guard lock(mutex_);
          if (!bonds_) return;
          events = bonds_->on_heartbeat(beat.node_name(), beat.incarnation(), beat.pid(), beat.state_id(),
                                        BondMonitor::Clock::now());
        }
        // Handled on the executor, not on this DDS thread (it logs and publishes diagnostics).
        if (!events.empty()) executor().post([this, events] { handle(events); });
      }));
  endpoints_.push_back(std::make_shared<core::Subscription<rcl_interfaces::msg::ParameterEvent>>(
      shared, core::dds_topic_name("parameter_events"), core::qos::kEvent,
      [this](const rcl_interfaces::msg::ParameterEvent& event) {
        if (event.changed_parameters().empty()) return;
        const std::string node = normalized_node_name(event.node());
        if (std::find(node_names_.begin(), node_names_.end(), node) == node_names_.end()) return;
        std::vector<core::Parameter> changed;
        for (const auto& p : event.changed_parameters()) changed.push_back(core::Parameter{p.name(), core::from_msg(p.value())});
        std::lock_guard lock(mutex_);
        runtime_parameters_.on_changed(node, changed);
      }));
  endpoints_.push_back(create_service<srv::ManageNodes_Request, srv::ManageNodes_Response>(
      "~/manage_nodes", [this](const srv::ManageNodes_Request& request) {
        srv::ManageNodes_Response reply;
        try {
          const Command command = command_from_id(request.command());
          log().info("manage_nodes: " + std::string(label(command)) + " requested");
          const CommandResult result = run_command(command);
          reply.success(result.success);
          reply.message(result.success ? std::string(label(command)) + " done" : result.message);
        } catch (const std::exception& e) {
          reply.success(false);
          reply.message(e.what());
        }
        return reply;
      }));
  endpoints_.push_back(create_service<srv::Trigger_Request, srv::Trigger_Response>(
      "~/is_active", [this](const srv::Trigger_Request&) {
        srv::Trigger_Response reply;
        std::lock_guard lock(mutex_);
        reply.success(system_active_ && problems_.empty());
        if (!system_active_) {
          reply.message("managed nodes are not active");
        } else if (!problems_.empty()) {
          reply.message("degraded: " + problems_.begin()->first + ": " + problems_.begin()->second);
        } else {
          reply.message("active");
        }
        return reply;
      }));
  std::ostringstream names;
  for (std::size_t i = 0; i < node_names_.size(); ++i) names << (i ? ", " : "") << node_names_[i];
  log().info("managing " + names.str() + "; bond_timeout " + std::to_string(get<double>("bond_timeout_s")) + " s");
  update_diagnostics();
  return CallbackReturn::Success;
}

core::CallbackReturn LifecycleManagerNode::on_activate(State) {
  {
    std::lock_guard lock(mutex_);
    watching_ = true;
  }
  // Not awaited: the startup's result goes to the log, diagnostics and is_active (a launcher
  // activating the manager must not wait transition_timeout_s per node in one callback).
  post([this] {
    const CommandResult r = sequencer_->run(Command::Startup);
    std::lock_guard lock(mutex_);
    system_active_ = sequencer_->system_active();
    for (const std::string& n : node_names_) expected_[n] = State::Active;
    if (!r.success) problems_["startup"] = r.message;
    else problems_.erase("startup");
  });
  update_diagnostics();
  return CallbackReturn::Success;
}

core::CallbackReturn LifecycleManagerNode::on_deactivate(State) {
  std::lock_guard lock(mutex_);
  watching_ = false;
  return CallbackReturn::Success;
}

core::CallbackReturn LifecycleManagerNode::on_cleanup(State) {
  teardown();
  return CallbackReturn::Success;
}

core::CallbackReturn LifecycleManagerNode::on_shutdown(State) {
  teardown();
  return CallbackReturn::Success;
}

void LifecycleManagerNode::teardown() {
  endpoints_.clear();  // no heartbeat, event or request after this
  monitor_ = std::jthread();
  worker_ = std::jthread();  // the running job (if any) finishes first
  sequencer_.reset();
  driver_.reset();
  std::lock_guard lock(mutex_);
  bonds_.reset();
  jobs_.clear();
  watching_ = false;
  system_active_ = false;
}

void LifecycleManagerNode::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(Job{std::move(job)});
  }
  jobs_changed_.notify_all();
}

CommandResult LifecycleManagerNode::run_command(Command command) {
  auto done = std::make_shared<std::promise<CommandResult>>();
  std::future<CommandResult> result = done->get_future();
  post([this, command, done] {
    CommandResult r = sequencer_->run(command);
    {
      std::lock_guard lock(mutex_);
      system_active_ = sequencer_->system_active();
      for (const std::string& n : node_names_) expected_[n] = goal_of(command);
      if (command == Command::Startup || command == Command::Resume) {
        if (!r.success) problems_["startup"] = r.message;
        else problems_.erase("startup");
      }
    }
    update_diagnostics();
    done->set_value(std::move(r));
  });
  return result.get();
}

void LifecycleManagerNode::handle(const std::vector<BondMonitor::Event>& events) {
  for (const BondMonitor::Event& e : events) {
    switch (e.kind) {
      case BondMonitor::Event::Kind::Silent: {
        const std::string text = "bond broken: no heartbeat for " +
                                 std::to_string(std::chrono::duration<double>(e.silence).count()) + " s";
        log().error(e.node + ": " + text + " (presumed dead)");
        set_problem(e.node, text);
        break;
      }
      case BondMonitor::Event::Kind::Back:
        log().warn(e.node + ": heartbeats again from the same process (it was late, not dead)");
        set_problem(e.node, "");
        break;
      case BondMonitor::Event::Kind::Respawned: {
        bool restore_it = false;
        {
          std::lock_guard lock(mutex_);
          restore_it = watching_ && attempt_respawn_reconnection_;
        }
        if (!restore_it) {
          log().warn(e.node + ": respawned (pid " + std::to_string(e.pid) + "); not restored (" +
                     (attempt_respawn_reconnection_ ? "manager not active" : "attempt_respawn_reconnection is false") + ")");
          set_problem(e.node, "respawned and not restored");
          break;
        }
        log().warn(e.node + ": respawned (new incarnation, pid " + std::to_string(e.pid) + "), was " +
                   std::string(core::label(e.last_state)) + ": restoring");
        set_problem(e.node, "respawned (pid " + std::to_string(e.pid) + "), restoring");
        post([this, node = e.node, state = e.last_state, pid = e.pid] { restore(node, state, pid); });
        break;
      }
    }
  }
}

void LifecycleManagerNode::restore(const std::string& node, State old_state, std::uint32_t pid) {
  State target = old_state;
  std::vector<core::Parameter> parameters;
  {
    std::lock_guard lock(mutex_);
    if (target != State::Unconfigured && target != State::Inactive && target != State::Active) {
      target = expected_[node];  // the old one died mid-transition (or was never heard in a steady state)
    }
    parameters = runtime_parameters_.of(node);
  }
  if (target == State::Finalized || target == State::Unknown) target = State::Unconfigured;
  std::string names;
  for (const core::Parameter& p : parameters) names += (names.empty() ? "" : ", ") + p.name;
  log().info("restore " + node + " (pid " + std::to_string(pid) + ") to " + std::string(core::label(target)) + " with " +
             std::to_string(parameters.size()) + " run-time parameter(s)" + (names.empty() ? "" : ": " + names));
  std::string error;
  const std::optional<State> now = driver_->get_state(node, error);
  if (!now) {
    set_problem(node, "restore failed: cannot read its state: " + error);
    log().error(node + ": restore failed: cannot read its state: " + error);
    return;
  }
  if (!parameters.empty()) {
    const std::string rejected = driver_->set_parameters(node, parameters);
    if (!rejected.empty()) {
      const std::string text = "restore failed: setting its run-time parameters (" + names + ") failed: " + rejected;
      log().error(node + ": " + text);
      set_problem(node, text);
      return;
    }
    log().info(node + ": run-time parameters set (" + names + ")");
  }
  const CommandResult r = sequencer_->bring_to(node, target);
  if (!r.success) {
    log().error(node + ": restore failed: " + r.message);
    set_problem(node, "restore failed: " + r.message);
    return;
  }
  log().info(node + ": restored to " + std::string(core::label(target)));
  set_problem(node, "");
}

void LifecycleManagerNode::set_problem(const std::string& node, std::string text) {
  {
    std::lock_guard lock(mutex_);
    if (text.empty()) problems_.erase(node);
    else problems_[node] = std::move(text);
  }
  update_diagnostics();
}

void LifecycleManagerNode::update_diagnostics() {
  std::vector<std::pair<std::string, std::string>> values;
  core::DiagnosticLevel level = core::DiagnosticLevel::Ok;
  std::string message;
  {
    std::lock_guard lock(mutex_);
    for (const std::string& n : node_names_) {
      const auto it = problems_.find(n);
      std::string v = it != problems_.end() ? it->second : (bonds_ && bonds_->alive(n) ? "ok" : "no heartbeat yet");
      values.emplace_back(n, std::move(v));
    }
    if (!problems_.empty()) {
      level = core::DiagnosticLevel::Error;
      for (const auto& [n, p] : problems_) message += (message.empty() ? "" : "; ") + n + ": " + p;
    } else if (system_active_) {
      message = "managed nodes active";
    } else {
      level = core::DiagnosticLevel::Warn;
      message = "managed nodes not active";
    }
    values.emplace_back("system_active", system_active_ ? "true" : "false");
  }
  set_diagnostic(level, std::move(message), std::move(values));
}

}  // namespace ddc::lifecycle_manager
