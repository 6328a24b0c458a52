#include "ddc/stack_experiment/stack_client.hpp"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <thread>
#include <typeinfo>

#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/qos.hpp"

namespace ddc::stack_experiment {
namespace {

using namespace std::chrono_literals;
namespace srv = ddc_srvs::srv;
namespace msg = ddc_msgs::msg;

double seconds(const builtin_interfaces::msg::Time& t) {
  return static_cast<double>(core::from_time_msg(t)) * 1e-9;
}

/// Drops samples more than @p keep_s older than the newest (a run is minutes of sim time).
template <class T>
void trim(std::deque<T>& samples, double keep_s) {
  while (!samples.empty() && samples.back().time_s - samples.front().time_s > keep_s) samples.pop_front();
}

struct Stamped {
  double time_s = 0;
  double value = 0;
};

/// The value in force at @p t_s: the newest sample at or before it (the first one before any).
double value_at(const std::deque<Stamped>& samples, double t_s) {
  if (samples.empty()) return 0.0;
  auto it = std::upper_bound(samples.begin(), samples.end(), t_s,
                             [](double t, const Stamped& s) { return t < s.time_s; });
  if (it == samples.begin()) return it->value;
  return std::prev(it)->value;
}

}  // namespace

struct StackClient::Topics {
  mutable std::mutex mutex;
  mutable std::condition_variable clock_advanced;
  std::optional<double> clock_s;
  std::deque<Frame> frames;          // vehicle/state, ankle and command filled at read time
  std::deque<Stamped> ankle;         // joint_state position
  std::deque<Stamped> command;       // joint_command position
  std::deque<Tick> ticks;            // controller/status
  std::optional<ModelInfo> model;
  std::map<std::string, std::map<std::string, std::string>> diagnostics;  // node → key → value
  std::map<std::string, std::vector<std::string>> faults;                  // node → faults seen

  std::shared_ptr<core::Subscription<rosgraph_msgs::msg::Clock>> clock_sub;
  std::shared_ptr<core::Subscription<msg::VehicleState>> vehicle_sub;
  std::shared_ptr<core::Subscription<msg::JointState>> joint_sub;
  std::shared_ptr<core::Subscription<msg::JointCommand>> command_sub;
  std::shared_ptr<core::Subscription<msg::ControllerStatus>> status_sub;
  std::shared_ptr<core::Subscription<msg::TrainerModel>> model_sub;
  std::shared_ptr<core::Subscription<diagnostic_msgs::msg::DiagnosticArray>> diagnostics_sub;
};

StackClient::StackClient(std::shared_ptr<core::Context> context, std::vector<std::string> node_names,
                         std::chrono::nanoseconds timeout)
    : context_(std::move(context)), nodes_(std::move(node_names)), timeout_(timeout), topics_(std::make_unique<Topics>()) {
  Topics& t = *topics_;
  // Callbacks run on DDS threads (no executor): each only appends under the mutex.
  t.clock_sub = std::make_shared<core::Subscription<rosgraph_msgs::msg::Clock>>(
      context_, core::dds_topic_name("clock"), core::qos::kClock, [&t](const rosgraph_msgs::msg::Clock& c) {
        {
          std::lock_guard lock(t.mutex);
          const double s = seconds(c.clock());
          if (!t.clock_s || s > *t.clock_s) t.clock_s = s;
        }
        t.clock_advanced.notify_all();
      });
  t.vehicle_sub = std::make_shared<core::Subscription<msg::VehicleState>>(
      context_, core::dds_topic_name("vehicle/state"), core::qos::kSensor.with_depth(1000),
      [&t](const msg::VehicleState& m) {
        std::lock_guard lock(t.mutex);
        t.frames.push_back(Frame{seconds(m.stamp()), m.speed_kmh(), 0.0, 0.0});
        trim(t.frames, kBufferSeconds);
      });
  t.joint_sub = std::make_shared<core::Subscription<msg::JointState>>(
      context_, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor.with_depth(1000),
      [&t](const msg::JointState& m) {
        if (m.position_deg().empty()) return;
        std::lock_guard lock(t.mutex);
        t.ankle.push_back(Stamped{seconds(m.stamp()), m.position_deg().front()});
        trim(t.ankle, kBufferSeconds);
      });
  t.command_sub = std::make_shared<core::Subscription<msg::JointCommand>>(
      context_, core::dds_topic_name("musashi/joint_command"), core::qos::kCommand.with_depth(1000),
      [&t](const msg::JointCommand& m) {
        if (m.position_deg().empty()) return;
        std::lock_guard lock(t.mutex);
        t.command.push_back(Stamped{seconds(m.stamp()), m.position_deg().front()});
        trim(t.command, kBufferSeconds);
      });
  t.status_sub = std::make_shared<core::Subscription<msg::ControllerStatus>>(
      context_, core::dds_topic_name("controller/status"), core::qos::kSensor.with_depth(1000),
      [&t](const msg::ControllerStatus& m) {
        std::lock_guard lock(t.mutex);
        t.ticks.push_back(Tick{seconds(m.stamp()), m.mode(), m.target_kmh(), m.speed_kmh(), m.command_deg(),
                               m.solve_time_us()});
        trim(t.ticks, kBufferSeconds);
      });
  t.model_sub = std::make_shared<core::Subscription<msg::TrainerModel>>(
      context_, core::dds_topic_name("trainer/model"), core::qos::kLatched, [&t](const msg::TrainerModel& m) {
        std::lock_guard lock(t.mutex);
        t.model = ModelInfo{m.version(), m.dataset_id(), m.test_loss(),
                            std::string(m.model().begin(), m.model().end())};
      });
  t.diagnostics_sub = std::make_shared<core::Subscription<diagnostic_msgs::msg::DiagnosticArray>>(
      context_, core::dds_topic_name("diagnostics"), core::qos::kEvent,
      [&t](const diagnostic_msgs::msg::DiagnosticArray& a) {
        std::lock_guard lock(t.mutex);
        for (const auto& s : a.status()) {
          auto& values = t.diagnostics[s.name()];
          values["message"] = s.message();
          for (const auto& kv : s.values()) {
            values[kv.key()] = kv.value();
            if (kv.key() != "fault" || kv.value() == "none") continue;
            auto& seen = t.faults[s.name()];
            if (seen.empty() || seen.back() != kv.value()) seen.push_back(kv.value());
          }
        }
      });
  for (const std::string& node : nodes_) {
    client<srv::GetState_Request, srv::GetState_Response>(node + "/get_state");
    client<srv::ChangeState_Request, srv::ChangeState_Response>(node + "/change_state");
    client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(
        node + "/set_parameters_atomically");
  }
}

StackClient::~StackClient() {
  clients_.clear();
  topics_.reset();
}

template <class Req, class Rep>
core::Client<Req, Rep>& StackClient::client(const std::string& service) {
  std::shared_ptr<void>& slot = clients_[service + "|" + typeid(Req).name()];
  if (!slot) slot = std::make_shared<core::Client<Req, Rep>>(context_, service);
  return *std::static_pointer_cast<core::Client<Req, Rep>>(slot);
}

core::State StackClient::get_state(const std::string& node) {
  try {
    const auto reply = client<srv::GetState_Request, srv::GetState_Response>(node + "/get_state")
                           .call(srv::GetState_Request{}, timeout_);
    return static_cast<core::State>(reply.current_state().id());
  } catch (const core::ServiceError& e) {
    throw StackError(node + ": " + e.what());
  }
}

void StackClient::change_state(const std::string& node, core::Transition transition) {
  srv::ChangeState_Request request;
  request.transition(core::transition_msg(static_cast<std::uint8_t>(transition)));
  srv::ChangeState_Response reply;
  try {
    reply = client<srv::ChangeState_Request, srv::ChangeState_Response>(node + "/change_state").call(request, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(node + ": " + std::string(core::label(transition)) + ": " + e.what());
  }
  if (!reply.success()) {
    throw StackError(node + ": " + std::string(core::label(transition)) + " failed (now " +
                     reply.current_state().label() + "): " + reply.reason());
  }
}

void StackClient::wait_all_active(std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    std::string missing;
    for (const std::string& node : nodes_) {
      std::string state;
      try {
        const auto reply = client<srv::GetState_Request, srv::GetState_Response>(node + "/get_state")
                               .call(srv::GetState_Request{}, 1s);
        if (static_cast<core::State>(reply.current_state().id()) == core::State::Active) continue;
        state = reply.current_state().label();
      } catch (const core::ServiceError&) {
        state = "not found";
      }
      missing += (missing.empty() ? "" : ", ") + node + " (" + state + ")";
    }
    if (missing.empty()) return;
    if (std::chrono::steady_clock::now() >= deadline) {
      throw StackError("not active within " + std::to_string(std::chrono::duration_cast<std::chrono::seconds>(timeout).count()) +
                       " s: " + missing);
    }
    std::this_thread::sleep_for(200ms);
  }
}

void StackClient::set_parameters(const std::string& node, const std::vector<core::Parameter>& parameters) {
  srv::SetParametersAtomically_Request request;
  for (const core::Parameter& p : parameters) request.parameters().push_back(core::to_msg(p));
  srv::SetParametersAtomically_Response reply;
  try {
    reply = client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(
                node + "/set_parameters_atomically")
                .call(request, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(node + ": set parameters: " + e.what());
  }
  if (!reply.result().successful()) {
    std::string names;
    for (const core::Parameter& p : parameters) names += (names.empty() ? "" : ", ") + p.name;
    throw StackError(node + ": set " + names + " refused: " + reply.result().reason());
  }
}

core::ParameterValue StackClient::get_parameter(const std::string& node, const std::string& name) {
  srv::GetParameters_Request request;
  request.names({name});
  srv::GetParameters_Response reply;
  try {
    reply = client<srv::GetParameters_Request, srv::GetParameters_Response>(node + "/get_parameters")
                .call(request, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(node + ": get " + name + ": " + e.what());
  }
  if (reply.values().size() != 1) throw StackError(node + ": get " + name + ": malformed reply");
  core::ParameterValue value = core::from_msg(reply.values().front());
  if (std::holds_alternative<std::monostate>(value)) throw StackError(node + ": " + name + " is not declared");
  return value;
}

void StackClient::reconfigure(const std::string& node, const std::vector<core::Parameter>& parameters) {
  if (get_state(node) == core::State::Active) change_state(node, core::Transition::Deactivate);
  if (get_state(node) == core::State::Inactive) change_state(node, core::Transition::Cleanup);
  if (!parameters.empty()) set_parameters(node, parameters);
  change_state(node, core::Transition::Configure);
  change_state(node, core::Transition::Activate);
}

std::string StackClient::trigger(const std::string& service) {
  srv::Trigger_Response reply;
  try {
    reply = client<srv::Trigger_Request, srv::Trigger_Response>(service).call(srv::Trigger_Request{}, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(service + ": " + e.what());
  }
  if (!reply.success()) throw StackError(service + ": " + reply.message());
  return reply.message();
}

std::string StackClient::record(const std::string& recorder, const std::string& command) {
  srv::Record_Request request;
  request.command(command);
  srv::Record_Response reply;
  const std::string service = recorder + "/record";
  try {
    reply = client<srv::Record_Request, srv::Record_Response>(service).call(request, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(service + ": " + e.what());
  }
  if (!reply.success()) throw StackError(service + " " + command + ": " + reply.reason());
  return reply.session_dir();
}

void StackClient::train(const std::string& trainer, const std::string& dataset_path, std::uint64_t seed,
                        std::uint32_t epochs) {
  srv::Train_Request request;
  request.dataset_path(dataset_path);
  request.seed(seed);
  request.epochs(epochs);
  srv::Train_Response reply;
  const std::string service = trainer + "/train";
  try {
    reply = client<srv::Train_Request, srv::Train_Response>(service).call(request, timeout_);
  } catch (const core::ServiceError& e) {
    throw StackError(service + ": " + e.what());
  }
  if (!reply.accepted()) throw StackError(service + " '" + dataset_path + "': " + reply.reason());
}

std::optional<double> StackClient::sim_time_s() const {
  std::lock_guard lock(topics_->mutex);
  return topics_->clock_s;
}

void StackClient::wait_sim_time(double t_s, std::chrono::nanoseconds stall_timeout) const {
  std::unique_lock lock(topics_->mutex);
  std::optional<double> last = topics_->clock_s;
  while (!topics_->clock_s || *topics_->clock_s < t_s) {
    const bool advanced = topics_->clock_advanced.wait_for(
        lock, stall_timeout, [&] { return topics_->clock_s && (!last || *topics_->clock_s > *last); });
    if (!advanced) {
      throw StackError("`clock` stalled at " + (last ? std::to_string(*last) + " s" : std::string("no sample")) +
                       " for " + std::to_string(std::chrono::duration<double>(stall_timeout).count()) +
                       " s of wall time (is plant_sim active?)");
    }
    last = topics_->clock_s;
  }
}

std::optional<ModelInfo> StackClient::latest_model() const {
  std::lock_guard lock(topics_->mutex);
  return topics_->model;
}

std::string StackClient::diagnostic_value(const std::string& node, const std::string& key) const {
  std::lock_guard lock(topics_->mutex);
  const auto n = topics_->diagnostics.find(node);
  if (n == topics_->diagnostics.end()) return "";
  const auto v = n->second.find(key);
  return v == n->second.end() ? "" : v->second;
}

std::string StackClient::diagnostics_text(const std::string& node) const {
  std::lock_guard lock(topics_->mutex);
  const auto n = topics_->diagnostics.find(node);
  if (n == topics_->diagnostics.end()) return "";
  std::string out;
  for (const auto& [key, value] : n->second) {
    if (!out.empty()) out += ", ";
    out += key + "=" + value;
  }
  return out;
}

std::vector<std::string> StackClient::faults(const std::string& node) const {
  std::lock_guard lock(topics_->mutex);
  const auto it = topics_->faults.find(node);
  return it == topics_->faults.end() ? std::vector<std::string>{} : it->second;
}

void StackClient::clear_faults(const std::string& node) {
  std::lock_guard lock(topics_->mutex);
  topics_->faults.erase(node);
}

std::vector<Frame> StackClient::frames(double from_s, double to_s) const {
  std::lock_guard lock(topics_->mutex);
  std::vector<Frame> out;
  for (const Frame& f : topics_->frames) {
    if (f.time_s < from_s || f.time_s > to_s) continue;
    Frame g = f;
    g.ankle_deg = value_at(topics_->ankle, f.time_s);
    g.command_deg = value_at(topics_->command, f.time_s);
    out.push_back(g);
  }
  // Best-effort samples may arrive out of order across a hiccup, and a sample published twice at
  // one node time (a frame and the watchdog in one sim step) shows twice: the metrics need
  // strictly increasing times, so keep the last (newest) of each stamp.
  std::stable_sort(out.begin(), out.end(), [](const Frame& a, const Frame& b) { return a.time_s < b.time_s; });
  std::vector<Frame> unique;
  for (const Frame& f : out) {
    if (!unique.empty() && unique.back().time_s == f.time_s) {
      unique.back() = f;
    } else {
      unique.push_back(f);
    }
  }
  return unique;
}

std::vector<Tick> StackClient::ticks(double from_s, double to_s) const {
  std::lock_guard lock(topics_->mutex);
  std::vector<Tick> out;
  for (const Tick& t : topics_->ticks) {
    if (t.time_s >= from_s && t.time_s <= to_s) out.push_back(t);
  }
  std::stable_sort(out.begin(), out.end(), [](const Tick& a, const Tick& b) { return a.time_s < b.time_s; });
  return out;
}

}  // namespace ddc::stack_experiment
