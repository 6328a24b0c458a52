// ddcctl — introspect and drive a running ddc-drive system, modelled on the ros2 CLI.
// Exit codes: 0 done, 1 failed (not found, timeout, rejected), 2 bad command line.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/service.hpp"
#include "ddc/types/registry.hpp"
#include "graph.hpp"

namespace {

namespace core = ddc::core;
namespace srv = ddc_srvs::srv;
using Seconds = std::chrono::duration<double>;

constexpr const char* kUsage = R"(usage: ddcctl [--timeout S] [--spin-time S] [--security DIR] COMMAND ...
  node list                               nodes on this ROS_DOMAIN_ID
  topic list [-t]                         topics (-t: with type and publisher/subscriber counts)
  topic info TOPIC                        type, publishers and subscribers with their QoS
  topic echo TOPIC [--once] [--count N]   print samples as YAML
  topic hz TOPIC [--duration S]           print the receive rate every second
  param list NODE
  param get NODE NAME
  param set NODE NAME VALUE               VALUE in YAML: 3, 0.5, true, abc, [1, 2]
  param describe NODE NAME
  param dump NODE                         all parameters as a ROS 2 parameter file
  lifecycle get NODE
  lifecycle set NODE TRANSITION           configure, activate, deactivate, cleanup, shutdown or an id
  lifecycle list NODE                     transitions available from the current state
  service call SERVICE TYPE [key:=value]  call a node service; TYPE ddc_srvs/srv/Trigger (e.g.
                                          controller/rearm, controller/e_stop), …/Record
                                          (command:=start|stop|split) or …/Train
                                          (dataset_path:=P seed:=S epochs:=E) or …/ManageNodes
                                          (command:=0..4 or startup|pause|resume|reset|shutdown)
  component list [CONTAINER]              nodes loaded in every container (or in CONTAINER)
  component load CONTAINER PLUGIN [--name N] [--namespace NS] [--params-file F]... [-p k:=v]... [--activate]
                                          load a node into a ddc_container; prints its unique id
  component unload CONTAINER ID           shut a loaded node down and unload it
  component types CONTAINER               (not served: run `ddc_container --list-plugins`)
  lifecycle-manager startup|pause|resume|reset|shutdown [MANAGER]
                                          nav2's manage_nodes (MANAGER default lifecycle_manager)
  lifecycle-manager is-active [MANAGER]   exit 0 when the managed system is active, else 1
Options: --timeout S  bound on discovery and each request (default 10)
         --spin-time S  how long list commands collect discovery (default 2)
         --security DIR  DDS-Security with the operator identity of the keystore DIR
                         (scripts/make_security.sh): enclave ddcctl, or $ROS_SECURITY_ENCLAVE_OVERRIDE
Environment: ROS_DOMAIN_ID, FASTRTPS_DEFAULT_PROFILES_FILE; ROS_SECURITY_ENABLE=true with
             ROS_SECURITY_KEYSTORE=DIR as --security DIR
)";

/// A failure to report with exit code 1.
struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// A bad command line (exit code 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::atomic<bool> g_interrupted{false};

struct Options {
  Seconds timeout{10.0};
  Seconds spin_time{2.0};
  std::optional<std::string> keystore;  ///< --security DIR
  std::vector<std::string> args;  ///< positional + command flags
};

double parse_seconds(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && value > 0) return value;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " " + text + ": must be a number of seconds > 0");
}

class Session {
 public:
  explicit Session(const Options& options) : options_(options) {
    core::ContextOptions context_options;
    context_options.name = "ddcctl";
    context_options.discovery_listener = &graph_;
    context_options.super_client = true;  // with ROS_DISCOVERY_SERVER: see every endpoint, not only matching ones
    if (options_.keystore) {
      const char* override_name = std::getenv("ROS_SECURITY_ENCLAVE_OVERRIDE");
      context_options.security = ddc::security::enclave_in(
          *options_.keystore, override_name != nullptr && *override_name != '\0' ? override_name : "ddcctl");
    }
    context_ = core::Context::create(context_options);
  }

  std::chrono::nanoseconds timeout() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(options_.timeout);
  }
  std::chrono::nanoseconds spin_time() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(options_.spin_time);
  }
  ddcctl::Graph& graph() { return graph_; }
  std::shared_ptr<core::Context> context() { return context_; }

  /// Calls `<node>/<service>`; a missing node or a timeout becomes a Failure naming the node.
  template <class Req, class Rep>
  Rep call(const std::string& node, const std::string& service, Req request = {}) {
    core::validate_node_name(node);
    core::Client<Req, Rep> client(context_, node + "/" + service);
    if (!client.wait_for_service(timeout())) {
      throw Failure("node '" + node + "' not found on ROS_DOMAIN_ID " + std::to_string(context_->domain_id()) +
                    " within " + seconds(options_.timeout) + " (no server for " + node + "/" + service + ")");
    }
    try {
      return client.call(std::move(request), timeout());
    } catch (const core::ServiceError& e) {
      throw Failure(std::string("node '") + node + "': " + e.what());
    }
  }

  static std::string seconds(Seconds s) {
    std::ostringstream out;
    out << s.count() << " s";
    return out.str();
  }

 private:
  Options options_;
  ddcctl::Graph graph_;  // declared before the context: it must outlive the participant
  std::shared_ptr<core::Context> context_;
};

using ddcctl::Endpoint;

// --- node / topic ----------------------------------------------------------------------------

int node_list(Session& s) {
  std::this_thread::sleep_for(s.spin_time());
  std::set<std::string> nodes;
  for (const Endpoint& e : s.graph().endpoints()) {
    const core::RosName n = core::ros_name_of(e.topic);
    const std::string suffix = "/get_state";
    if (e.writer && n.kind == core::TopicKind::Reply && n.name.ends_with(suffix)) {
      nodes.insert(n.name.substr(0, n.name.size() - suffix.size()));
    }
  }
  for (const auto& n : nodes) std::cout << n << '\n';
  return 0;
}

std::string ros_type(const std::string& dds_type) {
  const ddc::types::TypeInfo* info = ddc::types::find_type(dds_type);
  return info ? std::string(info->ros_name) : dds_type;
}

struct TopicSummary {
  std::set<std::string> types;
  int publishers = 0;
  int subscribers = 0;
};

std::map<std::string, TopicSummary> topics_of(const std::vector<Endpoint>& endpoints) {
  std::map<std::string, TopicSummary> topics;
  for (const Endpoint& e : endpoints) {
    const core::RosName n = core::ros_name_of(e.topic);
    if (n.kind != core::TopicKind::Topic) continue;
    TopicSummary& t = topics[n.name];
    t.types.insert(e.type);
    (e.writer ? t.publishers : t.subscribers)++;
  }
  return topics;
}

int topic_list(Session& s, bool with_types) {
  std::this_thread::sleep_for(s.spin_time());
  for (const auto& [name, t] : topics_of(s.graph().endpoints())) {
    std::cout << name;
    if (with_types) {
      std::cout << " [";
      bool first = true;
      for (const auto& type : t.types) {
        std::cout << (first ? "" : ", ") << ros_type(type);
        first = false;
      }
      std::cout << "] " << t.publishers << " publisher" << (t.publishers == 1 ? "" : "s") << ", "
                << t.subscribers << " subscriber" << (t.subscribers == 1 ? "" : "s");
    }
    std::cout << '\n';
  }
  return 0;
}

/// Waits for a writer of @p topic and returns it; Failure when none appears in time.
Endpoint find_writer(Session& s, const std::string& topic) {
  const std::string dds = core::dds_topic_name(core::resolve_name(topic, ""));
  Endpoint found;
  const bool ok = s.graph().wait_until(
      [&](const std::vector<Endpoint>& endpoints) {
        for (const Endpoint& e : endpoints) {
          if (e.writer && e.topic == dds) {
            found = e;
            return true;
          }
        }
        return false;
      },
      s.timeout());
  if (!ok) throw Failure("no publisher of topic '" + topic + "' within " + Session::seconds(Seconds(s.timeout())));
  return found;
}

int topic_info(Session& s, const std::string& topic) {
  find_writer(s, topic);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the rest of the graph arrive
  const std::string dds = core::dds_topic_name(core::resolve_name(topic, ""));
  std::vector<Endpoint> endpoints;
  for (const Endpoint& e : s.graph().endpoints()) {
    if (e.topic == dds) endpoints.push_back(e);
  }
  const TopicSummary t = topics_of(endpoints)[core::resolve_name(topic, "")];
  std::cout << "Topic: " << topic << " (DDS " << dds << ")\n";
  for (const auto& type : t.types) std::cout << "Type: " << ros_type(type) << " (DDS " << type << ")\n";
  std::cout << "Publisher count: " << t.publishers << "\nSubscription count: " << t.subscribers << '\n';
  for (const Endpoint& e : endpoints) {
    std::cout << "  " << (e.writer ? "publisher " : "subscriber") << " participant '" << e.participant << "' "
              << (e.reliable ? "reliable" : "best-effort") << ", " << (e.transient_local ? "transient-local" : "volatile")
              << '\n';
  }
  return 0;
}

/// Subscribes to @p topic with the type and QoS its publisher offers, and calls @p on_sample
/// with each sample until it returns false, SIGINT, or @p deadline.
void subscribe_generic(Session& s, const std::string& topic, std::chrono::steady_clock::time_point deadline,
                       const std::function<bool(const ddc::types::TypeInfo&, const void*)>& on_sample) {
  const Endpoint writer = find_writer(s, topic);
  const ddc::types::TypeInfo* type = ddc::types::find_type(writer.type);
  if (type == nullptr) throw Failure("topic '" + topic + "' has type " + writer.type + ", which ddcctl does not know");
  eprosima::fastdds::dds::TypeSupport support(type->make_type());
  core::QosProfile qos{"echo",
                       writer.reliable ? core::Reliability::Reliable : core::Reliability::BestEffort,
                       writer.transient_local ? core::Durability::TransientLocal : core::Durability::Volatile, 100};
  // Locking (as in core::Subscription): Fast DDS holds the reader's mutex while it calls the
  // listener, and take_next_sample locks it again, so `mutex` is a leaf, never held around a
  // call into Fast DDS; one held around take_next_sample (the listener's thread: reader mutex,
  // then ours; reader->start() on this thread: ours, then the reader's) could deadlock, which
  // TSan reported as a lock-order inversion. Drains are serialised by an atomic hand-off
  // instead: a thread that finds a drain running leaves its request to that drain.
  std::mutex mutex;  // guards finished and on_sample's state
  std::condition_variable changed;
  bool finished = false;
  std::atomic<std::uint32_t> requests{0};
  std::optional<core::detail::ReaderEntity> reader;
  auto take_all = [&] {
    void* sample = support->createData();
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->reader().take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
      std::lock_guard lock(mutex);
      if (finished) break;
      if (info.valid_data && !on_sample(*type, sample)) finished = true;
    }
    support->deleteData(sample);
    changed.notify_all();
  };
  auto take = [&] {
    if (requests.fetch_add(1, std::memory_order_acq_rel) != 0) return;
    std::uint32_t handled = 1;
    for (;;) {
      take_all();
      const std::uint32_t left = requests.fetch_sub(handled, std::memory_order_acq_rel) - handled;
      if (left == 0) return;
      handled = left;
    }
  };
  // The listener calls take only after start() (ReaderEntity's gate), so `reader` is set by then.
  reader.emplace(s.context(), writer.topic, support, qos, take);
  reader->start();  // also takes the samples that arrived while the reader was being created
  std::unique_lock lock(mutex);
  while (!finished && !g_interrupted && std::chrono::steady_clock::now() < deadline) {
    changed.wait_for(lock, std::chrono::milliseconds(50));
  }
  const bool done = finished;
  lock.unlock();
  reader->stop();
  reader.reset();
  if (!done && !g_interrupted && deadline != std::chrono::steady_clock::time_point::max()) {
    throw Failure("no sample on topic '" + topic + "' within " + Session::seconds(Seconds(s.timeout())));
  }
}

int topic_echo(Session& s, const std::string& topic, long count) {
  long printed = 0;
  const auto deadline = count > 0 ? std::chrono::steady_clock::now() + s.timeout() : std::chrono::steady_clock::time_point::max();
  subscribe_generic(s, topic, deadline, [&](const ddc::types::TypeInfo& type, const void* sample) {
    ddc::types::YamlWriter out(std::cout);
    type.write_yaml(out, sample);
    std::cout << "---" << std::endl;
    return count <= 0 || ++printed < count;
  });
  return 0;
}

int topic_hz(Session& s, const std::string& topic, double duration_s) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> arrivals;  // s since start
  const auto start = Clock::now();
  auto last_report = start;
  const auto deadline = duration_s > 0 ? start + std::chrono::duration_cast<Clock::duration>(Seconds(duration_s))
                                       : Clock::time_point::max();
  subscribe_generic(s, topic, Clock::time_point::max(), [&](const ddc::types::TypeInfo&, const void*) {
    const auto now = Clock::now();  // on_sample calls are serialised by subscribe_generic
    arrivals.push_back(Seconds(now - start).count());
    if (now - last_report >= std::chrono::seconds(1) && arrivals.size() >= 2) {
      last_report = now;
      const std::size_t n = std::min<std::size_t>(arrivals.size(), 10000);
      const double span = arrivals.back() - arrivals[arrivals.size() - n];
      std::printf("average rate: %.3f Hz (window %zu)\n", span > 0 ? static_cast<double>(n - 1) / span : 0.0, n);
      std::fflush(stdout);
    }
    return now < deadline;
  });
  return 0;
}

// --- param -----------------------------------------------------------------------------------

std::vector<std::string> list_names(Session& s, const std::string& node) {
  const auto reply = s.call<srv::ListParameters_Request, srv::ListParameters_Response>(node, "list_parameters");
  return reply.result().names();
}

core::ParameterValue get_value(Session& s, const std::string& node, const std::string& name) {
  srv::GetParameters_Request req;
  req.names({name});
  const auto reply = s.call<srv::GetParameters_Request, srv::GetParameters_Response>(node, "get_parameters", req);
  if (reply.values().size() != 1) throw Failure("node '" + node + "' sent a malformed get_parameters reply");
  if (reply.values()[0].type() == 0) throw Failure("node '" + node + "' has no parameter '" + name + "'");
  return core::from_msg(reply.values()[0]);
}

int param_set(Session& s, const std::string& node, const std::string& name, const std::string& text) {
  srv::SetParametersAtomically_Request req;
  rcl_interfaces::msg::Parameter p;
  p.name(name);
  p.value(core::to_msg(core::parse_yaml_value(text)));
  req.parameters({p});
  const auto reply = s.call<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(
      node, "set_parameters_atomically", req);
  if (!reply.result().successful()) throw Failure("setting parameter failed: " + reply.result().reason());
  std::cout << "Set parameter successful\n";
  return 0;
}

int param_describe(Session& s, const std::string& node, const std::string& name) {
  srv::DescribeParameters_Request req;
  req.names({name});
  const auto reply =
      s.call<srv::DescribeParameters_Request, srv::DescribeParameters_Response>(node, "describe_parameters", req);
  if (!reply.successful()) throw Failure("node '" + node + "': " + reply.reason());
  for (const auto& msg : reply.descriptors()) {
    const core::ParameterDescriptor d = core::from_msg(msg);
    std::cout << "Parameter name: " << d.name << "\n  Type: " << core::type_name(d.type)
              << "\n  Description: " << d.description << "\n  Constraints:\n";
    if (d.read_only) std::cout << "    Read only: true\n";
    if (!d.additional_constraints.empty()) std::cout << "    " << d.additional_constraints << '\n';
    if (d.floating_point_range) {
      std::cout << "    Min value: " << core::to_string(d.floating_point_range->from)
                << "\n    Max value: " << core::to_string(d.floating_point_range->to) << '\n';
      if (d.floating_point_range->step != 0) std::cout << "    Step: " << core::to_string(d.floating_point_range->step) << '\n';
    }
    if (d.integer_range) {
      std::cout << "    Min value: " << d.integer_range->from << "\n    Max value: " << d.integer_range->to << '\n';
      if (d.integer_range->step != 0) std::cout << "    Step: " << d.integer_range->step << '\n';
    }
  }
  return 0;
}

/// YAML scalar/flow text of a value for a parameter file (strings quoted).
std::string yaml_text(const core::ParameterValue& value) {
  if (const auto* text = std::get_if<std::string>(&value)) return ddc::types::YamlWriter::format(*text);
  if (const auto* texts = std::get_if<std::vector<std::string>>(&value)) {
    std::string out = "[";
    for (std::size_t i = 0; i < texts->size(); ++i) out += (i ? ", " : "") + ddc::types::YamlWriter::format((*texts)[i]);
    return out + "]";
  }
  return core::to_string(value);
}

int param_dump(Session& s, const std::string& node) {
  const std::vector<std::string> names = list_names(s, node);
  srv::GetParameters_Request req;
  req.names(names);
  const auto reply = s.call<srv::GetParameters_Request, srv::GetParameters_Response>(node, "get_parameters", req);
  std::cout << node << ":\n  ros__parameters:\n";
  std::vector<std::string> open;  // nesting of the previous name ("pid.kp" → {"pid"})
  for (std::size_t i = 0; i < names.size() && i < reply.values().size(); ++i) {
    std::vector<std::string> parts;
    std::stringstream split(names[i]);
    for (std::string part; std::getline(split, part, '.');) parts.push_back(part);
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t k = common; k + 1 < parts.size(); ++k) {
      std::cout << std::string(4 + 2 * k, ' ') << parts[k] << ":\n";
      open.push_back(parts[k]);
    }
    std::cout << std::string(4 + 2 * (parts.size() - 1), ' ') << parts.back() << ": "
              << yaml_text(core::from_msg(reply.values()[i])) << '\n';
  }
  return 0;
}

// --- lifecycle -------------------------------------------------------------------------------

int lifecycle_get(Session& s, const std::string& node) {
  const auto reply = s.call<srv::GetState_Request, srv::GetState_Response>(node, "get_state");
  std::cout << reply.current_state().label() << " [" << static_cast<int>(reply.current_state().id()) << "]\n";
  return 0;
}

int lifecycle_set(Session& s, const std::string& node, const std::string& transition) {
  srv::ChangeState_Request req;
  const bool numeric = !transition.empty() && std::all_of(transition.begin(), transition.end(),
                                                          [](unsigned char c) { return std::isdigit(c) != 0; });
  if (numeric) {
    const int id = std::stoi(transition);
    if (id < 1 || id > 7) throw UsageError("transition id " + transition + ": must be 1..7");
    req.transition().id(static_cast<std::uint8_t>(id));
  } else {
    static const std::set<std::string> kLabels = {"configure", "cleanup", "activate", "deactivate", "shutdown"};
    if (kLabels.count(transition) == 0) {
      throw UsageError("unknown transition '" + transition + "' (configure, activate, deactivate, cleanup, shutdown or 1..7)");
    }
    req.transition().label(transition);
  }
  const auto reply = s.call<srv::ChangeState_Request, srv::ChangeState_Response>(node, "change_state", req);
  if (!reply.success()) {
    throw Failure("transition '" + transition + "' failed (now " + reply.current_state().label() + "): " + reply.reason());
  }
  std::cout << "Transitioning successful, now " << reply.current_state().label() << '\n';
  return 0;
}

int lifecycle_list(Session& s, const std::string& node) {
  const auto reply =
      s.call<srv::GetAvailableTransitions_Request, srv::GetAvailableTransitions_Response>(node, "get_available_transitions");
  for (const auto& t : reply.available_transitions()) {
    std::cout << "- " << t.transition().label() << " [" << static_cast<int>(t.transition().id()) << "]\n"
              << "\tStart: " << t.start_state().label() << "\n\tGoal: " << t.goal_state().label() << '\n';
  }
  return 0;
}

// --- dispatch --------------------------------------------------------------------------------

void expect_args(const std::vector<std::string>& a, std::size_t n, const char* what) {
  if (a.size() != n) throw UsageError(std::string("usage: ddcctl ") + what);
}

/// A ManageNodes command from its label or id (ddc_srvs ManageNodes_Request_Constants).
std::uint8_t manage_command(const std::string& text) {
  static const std::vector<std::string> kLabels = {"startup", "pause", "resume", "reset", "shutdown"};
  for (std::size_t i = 0; i < kLabels.size(); ++i) {
    if (text == kLabels[i] || text == std::to_string(i)) return static_cast<std::uint8_t>(i);
  }
  throw UsageError("manage_nodes command '" + text + "': expected startup, pause, resume, reset, shutdown or 0..4");
}

/// `service call`: the node services of ddc_srvs with their fields as key:=value arguments.
int service_call(Session& s, const std::string& service, const std::string& type,
                 const std::vector<std::string>& args) {
  const auto slash = service.rfind('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == service.size()) {
    throw UsageError("service '" + service + "': expected NODE/SERVICE, e.g. controller/rearm");
  }
  const std::string node = service.substr(0, slash), name = service.substr(slash + 1);
  std::map<std::string, std::string> fields;
  for (const std::string& a : args) {
    const auto sep = a.find(":=");
    if (sep == std::string::npos || sep == 0) throw UsageError("argument '" + a + "': expected key:=value");
    fields[a.substr(0, sep)] = a.substr(sep + 2);
  }
  const auto take = [&](const std::string& key, const std::string& fallback) {
    const auto it = fields.find(key);
    if (it == fields.end()) return fallback;
    std::string v = it->second;
    fields.erase(it);
    return v;
  };
  const auto number = [&](const std::string& key) -> std::uint64_t {
    const std::string text = take(key, "0");
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size()) {
      throw UsageError(key + ":=" + text + ": not a non-negative integer");
    }
    return value;
  };
  const auto no_leftovers = [&] {
    if (!fields.empty()) throw UsageError("unknown field '" + fields.begin()->first + "' for " + type);
  };
  bool ok = false;
  if (type == "ddc_srvs/srv/Trigger" || type == "Trigger") {
    no_leftovers();
    const auto r = s.call<srv::Trigger_Request, srv::Trigger_Response>(node, name);
    std::cout << "success: " << (r.success() ? "true" : "false") << "\nmessage: '" << r.message() << "'\n";
    ok = r.success();
  } else if (type == "ddc_srvs/srv/Record" || type == "Record") {
    srv::Record_Request request;
    request.command(take("command", ""));
    no_leftovers();
    const auto r = s.call<srv::Record_Request, srv::Record_Response>(node, name, request);
    std::cout << "success: " << (r.success() ? "true" : "false") << "\nreason: '" << r.reason()
              << "'\nsession_dir: '" << r.session_dir() << "'\n";
    ok = r.success();
  } else if (type == "ddc_srvs/srv/Train" || type == "Train") {
    srv::Train_Request request;
    request.dataset_path(take("dataset_path", ""));
    request.seed(number("seed"));
    const std::uint64_t epochs = number("epochs");
    if (epochs > UINT32_MAX) throw UsageError("epochs:=" + std::to_string(epochs) + ": too large");
    request.epochs(static_cast<std::uint32_t>(epochs));
    no_leftovers();
    const auto r = s.call<srv::Train_Request, srv::Train_Response>(node, name, request);
    std::cout << "accepted: " << (r.accepted() ? "true" : "false") << "\nreason: '" << r.reason() << "'\n";
    ok = r.accepted();
  } else if (type == "ddc_srvs/srv/ManageNodes" || type == "ManageNodes") {
    srv::ManageNodes_Request request;
    request.command(manage_command(take("command", "")));
    no_leftovers();
    const auto r = s.call<srv::ManageNodes_Request, srv::ManageNodes_Response>(node, name, request);
    std::cout << "success: " << (r.success() ? "true" : "false") << "\nmessage: '" << r.message() << "'\n";
    ok = r.success();
  } else {
    throw UsageError("unknown service type '" + type + "' (ddc_srvs/srv/Trigger, Record, Train or ManageNodes)");
  }
  return ok ? 0 : 1;
}

/// Removes `flag` (and, for @p with_value, its value) from @p args; returns the value or "".
std::optional<std::string> take_flag(std::vector<std::string>& args, const std::string& flag, bool with_value) {
  for (auto it = args.begin(); it != args.end(); ++it) {
    if (*it != flag) continue;
    if (!with_value) {
      args.erase(it);
      return std::string();
    }
    if (it + 1 == args.end()) throw UsageError(flag + " needs a value");
    std::string value = *(it + 1);
    args.erase(it, it + 2);
    return value;
  }
  return std::nullopt;
}

// --- component (ddc_container) -----------------------------------------------------------------

/// Containers on the graph: servers of `<name>/_container/list_nodes`.
std::vector<std::string> containers(Session& s) {
  std::this_thread::sleep_for(s.spin_time());
  std::set<std::string> found;
  const std::string suffix = "/_container/list_nodes";
  for (const Endpoint& e : s.graph().endpoints()) {
    const core::RosName n = core::ros_name_of(e.topic);
    if (e.writer && n.kind == core::TopicKind::Reply && n.name.ends_with(suffix)) {
      found.insert(n.name.substr(0, n.name.size() - suffix.size()));
    }
  }
  return {found.begin(), found.end()};
}

int component_list(Session& s, const std::optional<std::string>& container) {
  const std::vector<std::string> names = container ? std::vector<std::string>{*container} : containers(s);
  for (const std::string& c : names) {
    const auto r = s.call<srv::ListNodes_Request, srv::ListNodes_Response>(c, "_container/list_nodes");
    std::cout << c << '\n';
    for (std::size_t i = 0; i < r.full_node_names().size(); ++i) {
      std::cout << "  " << (i < r.unique_ids().size() ? r.unique_ids()[i] : 0) << "  " << r.full_node_names()[i];
      if (i < r.plugin_names().size()) std::cout << "  (" << r.plugin_names()[i] << ")";
      std::cout << '\n';
    }
  }
  return 0;
}

int component_load(Session& s, const std::string& container, const std::string& plugin, std::vector<std::string> args) {
  srv::LoadNode_Request request;
  request.plugin_name(plugin);
  if (auto n = take_flag(args, "--name", true)) request.node_name(*n);
  if (auto n = take_flag(args, "--namespace", true)) request.node_namespace(*n);
  request.activate(take_flag(args, "--activate", false).has_value());
  std::vector<std::string> files;
  while (auto f = take_flag(args, "--params-file", true)) files.push_back(*f);
  request.parameter_files(files);
  std::vector<rcl_interfaces::msg::Parameter> parameters;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if ((args[i] != "-p" && args[i] != "--param") || i + 1 == args.size()) {
      throw UsageError("component load: unexpected argument '" + args[i] + "'");
    }
    const std::string& kv = args[++i];
    const auto sep = kv.find(":=");
    if (sep == std::string::npos || sep == 0) throw UsageError("-p " + kv + ": expected name:=value");
    parameters.push_back(core::to_msg(core::Parameter{kv.substr(0, sep), core::parse_yaml_value(kv.substr(sep + 2))}));
  }
  request.parameters(parameters);
  const auto r = s.call<srv::LoadNode_Request, srv::LoadNode_Response>(container, "_container/load_node", request);
  if (!r.success()) throw Failure("failed to load component " + plugin + " into '" + container + "': " + r.error_message());
  std::cout << "Loaded component " << r.unique_id() << " into '" << container << "' container node as '"
            << r.full_node_name() << "'\n";
  return 0;
}

int component_unload(Session& s, const std::string& container, const std::string& id_text) {
  std::uint64_t id = 0;
  const auto [end, ec] = std::from_chars(id_text.data(), id_text.data() + id_text.size(), id);
  if (ec != std::errc() || end != id_text.data() + id_text.size()) throw UsageError("ID " + id_text + ": not a number");
  srv::UnloadNode_Request request;
  request.unique_id(id);
  const auto r = s.call<srv::UnloadNode_Request, srv::UnloadNode_Response>(container, "_container/unload_node", request);
  if (!r.success()) throw Failure("failed to unload component " + id_text + " from '" + container + "': " + r.error_message());
  std::cout << "Unloaded component " << id << " from '" << container << "' container node\n";
  return 0;
}

// --- lifecycle-manager -------------------------------------------------------------------------

int lifecycle_manager(Session& s, const std::string& verb, const std::string& manager) {
  if (verb == "is-active") {
    const auto r = s.call<srv::Trigger_Request, srv::Trigger_Response>(manager, "is_active");
    std::cout << (r.success() ? "active" : "not active") << (r.message().empty() ? "" : ": " + r.message()) << '\n';
    return r.success() ? 0 : 1;
  }
  srv::ManageNodes_Request request;
  request.command(manage_command(verb));
  const auto r = s.call<srv::ManageNodes_Request, srv::ManageNodes_Response>(manager, "manage_nodes", request);
  if (!r.success()) throw Failure(verb + " failed: " + r.message());
  std::cout << r.message() << '\n';
  return 0;
}

int run(Options options) {
  std::vector<std::string>& a = options.args;
  if (auto t = take_flag(a, "--timeout", true)) options.timeout = Seconds(parse_seconds("--timeout", *t));
  if (auto t = take_flag(a, "--spin-time", true)) options.spin_time = Seconds(parse_seconds("--spin-time", *t));
  if (auto d = take_flag(a, "--security", true)) options.keystore = *d;
  if (a.size() < 2) throw UsageError("missing command");
  const std::string group = a[0], verb = a[1];
  std::vector<std::string> rest(a.begin() + 2, a.end());

  if (group == "node" && verb == "list") {
    expect_args(rest, 0, "node list");
    Session s(options);
    return node_list(s);
  }
  if (group == "topic") {
    if (verb == "list") {
      const bool types = take_flag(rest, "-t", false).has_value();
      expect_args(rest, 0, "topic list [-t]");
      Session s(options);
      return topic_list(s, types);
    }
    if (verb == "info") {
      expect_args(rest, 1, "topic info TOPIC");
      Session s(options);
      return topic_info(s, rest[0]);
    }
    if (verb == "echo") {
      long count = take_flag(rest, "--once", false) ? 1 : 0;
      if (auto c = take_flag(rest, "--count", true)) count = static_cast<long>(parse_seconds("--count", *c));
      expect_args(rest, 1, "topic echo TOPIC [--once] [--count N]");
      Session s(options);
      return topic_echo(s, rest[0], count);
    }
    if (verb == "hz") {
      double duration = 0;
      if (auto d = take_flag(rest, "--duration", true)) duration = parse_seconds("--duration", *d);
      expect_args(rest, 1, "topic hz TOPIC [--duration S]");
      Session s(options);
      return topic_hz(s, rest[0], duration);
    }
  }
  if (group == "param") {
    Session s(options);
    if (verb == "list") {
      expect_args(rest, 1, "param list NODE");
      for (const auto& n : list_names(s, rest[0])) std::cout << "  " << n << '\n';
      return 0;
    }
    if (verb == "get") {
      expect_args(rest, 2, "param get NODE NAME");
      const core::ParameterValue v = get_value(s, rest[0], rest[1]);
      std::cout << core::type_name(core::type_of(v)) << " value is: " << core::to_string(v) << '\n';
      return 0;
    }
    if (verb == "set") {
      expect_args(rest, 3, "param set NODE NAME VALUE");
      return param_set(s, rest[0], rest[1], rest[2]);
    }
    if (verb == "describe") {
      expect_args(rest, 2, "param describe NODE NAME");
      return param_describe(s, rest[0], rest[1]);
    }
    if (verb == "dump") {
      expect_args(rest, 1, "param dump NODE");
      return param_dump(s, rest[0]);
    }
  }
  if (group == "lifecycle") {
    Session s(options);
    if (verb == "get") {
      expect_args(rest, 1, "lifecycle get NODE");
      return lifecycle_get(s, rest[0]);
    }
    if (verb == "set") {
      expect_args(rest, 2, "lifecycle set NODE TRANSITION");
      return lifecycle_set(s, rest[0], rest[1]);
    }
    if (verb == "list") {
      expect_args(rest, 1, "lifecycle list NODE");
      return lifecycle_list(s, rest[0]);
    }
  }
  if (group == "component") {
    Session s(options);
    if (verb == "list") {
      if (rest.size() > 1) throw UsageError("usage: ddcctl component list [CONTAINER]");
      return component_list(s, rest.empty() ? std::nullopt : std::optional<std::string>(rest[0]));
    }
    if (verb == "load") {
      if (rest.size() < 2) throw UsageError("usage: ddcctl component load CONTAINER PLUGIN [options]");
      return component_load(s, rest[0], rest[1], std::vector<std::string>(rest.begin() + 2, rest.end()));
    }
    if (verb == "unload") {
      expect_args(rest, 2, "component unload CONTAINER ID");
      return component_unload(s, rest[0], rest[1]);
    }
  }
  if (group == "lifecycle-manager") {
    if (rest.size() > 1) throw UsageError("usage: ddcctl lifecycle-manager VERB [MANAGER]");
    if (verb != "is-active") manage_command(verb);  // a bad verb is a usage error before any DDS
    Session s(options);
    return lifecycle_manager(s, verb, rest.empty() ? "lifecycle_manager" : rest[0]);
  }
  if (group == "service" && verb == "call") {
    if (rest.size() < 2) throw UsageError("usage: service call SERVICE TYPE [key:=value ...]");
    Session s(options);
    return service_call(s, rest[0], rest[1], std::vector<std::string>(rest.begin() + 2, rest.end()));
  }
  throw UsageError("unknown command '" + group + " " + verb + "'");
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, [](int) { g_interrupted = true; });
  Options options;
  options.args.assign(argv + 1, argv + argc);
  if (options.args.empty() || options.args[0] == "--help" || options.args[0] == "-h") {
    std::fputs(kUsage, options.args.empty() ? stderr : stdout);
    return options.args.empty() ? 2 : 0;
  }
  try {
    return run(std::move(options));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "ddcctl: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ddcctl: %s\n", e.what());
    return 1;
  }
}
