#include "ddc/foxglove_bridge/bridge_node.hpp"

#include <set>

#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/foxglove_bridge/parameter_json.hpp"
#include "ddc/types/registry.hpp"

namespace ddc::foxglove {

using nlohmann::json;
namespace srv = ddc_srvs::srv;

namespace {

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

/// The service request types the `services` capability serves, by their DDS type name.
struct ServiceKind {
  std::string_view request_dds_type;
  std::string_view kind;
};
constexpr ServiceKind kServiceKinds[] = {
    {"ddc_srvs::srv::dds_::Trigger_Request_", "Trigger"},
    {"ddc_srvs::srv::dds_::Record_Request_", "Record"},
    {"ddc_srvs::srv::dds_::Train_Request_", "Train"},
};

/// The controller's re-arm: advertised only with allow_rearm (see the header).
constexpr std::string_view kRearmService = "controller/rearm";

ServiceMessageSchema message_schema(const std::string& ros_type) {
  const types::TypeInfo* info = types::find_type(ros_type);
  if (info == nullptr) return {};
  return {std::string(types::kCdrMessageEncoding), std::string(info->idl_name),
          std::string(types::kOmgIdlSchemaEncoding), std::string(info->omgidl_schema)};
}

template <class Rep>
std::vector<std::uint8_t> serialize(Rep& reply) {
  typename types::PubSubTypeOf<Rep>::type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&reply)());
  if (!type.serialize(&reply, &payload)) throw std::runtime_error("cannot serialize the reply");
  return {payload.data, payload.data + payload.length};
}

}  // namespace

// --- Worker ----------------------------------------------------------------------------------

FoxgloveBridgeNode::Worker::Worker()
    : thread_([this] {
        std::unique_lock lock(mutex_);
        for (;;) {
          changed_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
          if (jobs_.empty()) return;  // stopping, and every job done
          auto job = std::move(jobs_.front());
          jobs_.pop_front();
          lock.unlock();
          job();
          lock.lock();
        }
      }) {}

FoxgloveBridgeNode::Worker::~Worker() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void FoxgloveBridgeNode::Worker::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  changed_.notify_all();
}

// --- node ------------------------------------------------------------------------------------

FoxgloveBridgeNode::FoxgloveBridgeNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  using core::ParameterSpec;
  params_.address = declare<std::string>(
      ParameterSpec("address", "IP address the WebSocket server binds (127.0.0.1: this host only; 0.0.0.0: every "
                               "interface, which lets anyone on the network set parameters and call services)"),
      params_.address);
  params_.port = declare<std::int64_t>(
      ParameterSpec("port", "TCP port of the WebSocket server (0: an ephemeral port, logged)").integer_range_of(0, 65535),
      params_.port);
  params_.send_queue_bytes = declare<std::int64_t>(
      ParameterSpec("send_queue_bytes", "message frames queued per client at most [bytes]; older ones are dropped "
                                        "(counted) when a client cannot keep up")
          .integer_range_of(64 * 1024, std::int64_t{1} << 30),
      params_.send_queue_bytes);
  params_.graph_period_s = declare<double>(
      ParameterSpec("graph_period_s", "how often the DDS graph is compared with the advertised channels [s, wall]")
          .range(0.02, 10.0),
      params_.graph_period_s);
  params_.time_rate_hz = declare<double>(
      ParameterSpec("time_rate_hz", "time messages per wall second under use_sim_time [Hz]").range(1.0, 1000.0),
      params_.time_rate_hz);
  params_.call_timeout_s = declare<double>(
      ParameterSpec("call_timeout_s", "how long a parameter or service call to a node may take [s, wall]").range(0.1, 120.0),
      params_.call_timeout_s);
  params_.allow_rearm = declare<bool>(
      ParameterSpec("allow_rearm", "advertise controller/rearm to clients (re-arming stays a deliberate act: off "
                                   "unless the bridge is started with it)")
          .read_only_value(),
      params_.allow_rearm);
  set_diagnostic(core::DiagnosticLevel::Ok, "unconfigured");
}

FoxgloveBridgeNode::~FoxgloveBridgeNode() {
  stop();  // no callback runs on a half-destroyed node
  stop_serving();
}

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_configure(State) {
  try {
    params_.address = get<std::string>("address");
    params_.port = get<std::int64_t>("port");
    params_.send_queue_bytes = get<std::int64_t>("send_queue_bytes");
    params_.graph_period_s = get<double>("graph_period_s");
    params_.time_rate_hz = get<double>("time_rate_hz");
    params_.call_timeout_s = get<double>("call_timeout_s");
    params_.allow_rearm = get<bool>("allow_rearm");
    graph_ = std::make_unique<GraphListener>();
    core::ContextOptions options;
    options.domain_id = context().domain_id();
    options.name = name() + "_graph";
    options.transport = context().options().transport;
    options.super_client = true;  // with a discovery server: see every endpoint, not only matching ones
    options.discovery_listener = graph_.get();
    // The node's own identity (or none): the keystore has no enclave named "<node>_graph".
    options.security = context().enclave();
    options.security_from_environment = false;
    raw_context_ = core::Context::create(options);
    graph_->ignore_participant(raw_context_->participant().guid().guidPrefix);
  } catch (const std::exception& e) {
    raw_context_.reset();
    graph_.reset();
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_activate(State) {
  Server::Options o;
  o.address = params_.address;
  o.port = static_cast<std::uint16_t>(params_.port);
  o.name = "ddc-drive foxglove_bridge";
  o.capabilities = {"parameters", "parametersSubscribe", "services"};
  if (use_sim_time()) o.capabilities.push_back("time");
  o.supported_encodings = {std::string(types::kCdrMessageEncoding)};
  o.metadata = {{"ROS_DOMAIN_ID", std::to_string(context().domain_id())}, {"node", name()}};
  o.session_id = std::to_string(incarnation());
  o.queue_limits.max_data_bytes = static_cast<std::size_t>(params_.send_queue_bytes);

  Server::Handlers h;
  h.on_channel_subscribed = [this](std::uint32_t c) { executor().post([this, c] { subscribe_channel(c); }); };
  h.on_channel_unsubscribed = [this](std::uint32_t c) { executor().post([this, c] { unsubscribe_channel(c); }); };
  h.on_get_parameters = [this](ClientId client, GetParameters r) {
    worker_->post([this, client, r = std::move(r)] { get_parameters(client, r); });
  };
  h.on_set_parameters = [this](ClientId client, SetParameters r) {
    worker_->post([this, client, r = std::move(r)] { set_parameters(client, r); });
  };
  h.on_service_call = [this](ClientId client, ServiceCallRequest r) {
    worker_->post([this, client, r = std::move(r)] { call_service(client, r); });
  };
  worker_ = std::make_unique<Worker>();
  try {
    server_ = std::make_shared<Server>(o, std::move(h));
    server_->start();
  } catch (const std::exception& e) {
    server_.reset();
    worker_.reset();
    set_transition_reason(std::string("foxglove_bridge: ") + e.what() + " (parameters address, port)");
    return CallbackReturn::Failure;
  }
  bound_port_ = server_->port();
  log().info("serving the Foxglove WebSocket protocol on ws://" + params_.address + ":" +
             std::to_string(bound_port_.load()));

  parameter_events_ = create_subscription<rcl_interfaces::msg::ParameterEvent>(
      "parameter_events", core::qos::kEvent,
      [this](const rcl_interfaces::msg::ParameterEvent& e) { on_parameter_event(e); });
  refresh_graph();
  graph_timer_ = create_wall_timer(seconds(params_.graph_period_s), [this] { refresh_graph(); });
  if (use_sim_time()) {
    time_timer_ = create_wall_timer(seconds(1.0 / params_.time_rate_hz), [this] {
      const std::int64_t now = now_ns();
      if (now > 0 && now != last_time_ns_ && server_) server_->broadcast_time(static_cast<std::uint64_t>(now));
      last_time_ns_ = now;
    });
  }
  diagnostic_timer_ = create_wall_timer(std::chrono::seconds(1), [this] { update_diagnostic(); });
  update_diagnostic();
  return CallbackReturn::Success;
}

void FoxgloveBridgeNode::stop_serving() {
  for (auto* t : {&graph_timer_, &time_timer_, &diagnostic_timer_}) {
    if (*t) (*t)->cancel();
    t->reset();
  }
  parameter_events_.reset();
  if (server_) server_->stop();  // no handler runs after this
  worker_.reset();               // pending parameter and service jobs finish first
  clients_.clear();
  for (auto& [key, c] : channels_) c.reader.reset();  // no DDS callback reaches the server after this
  channels_.clear();
  channel_keys_.clear();
  services_.clear();
  {
    std::lock_guard lock(services_mutex_);
    services_by_id_.clear();
  }
  server_.reset();
  bound_port_ = 0;
  last_time_ns_ = -1;
}

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_deactivate(State) {
  stop_serving();
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_cleanup(State) {
  stop_serving();
  raw_context_.reset();
  graph_.reset();
  set_diagnostic(core::DiagnosticLevel::Ok, "unconfigured");
  return CallbackReturn::Success;
}

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_shutdown(State) { return on_cleanup(State::Unconfigured); }

FoxgloveBridgeNode::CallbackReturn FoxgloveBridgeNode::on_error(State) {
  on_cleanup(State::Unconfigured);
  return CallbackReturn::Success;
}

// --- graph → channels and services -----------------------------------------------------------

void FoxgloveBridgeNode::refresh_graph() {
  if (!server_ || !graph_) return;
  struct Seen {
    std::string topic, type;
    int writers = 0;
    bool reliable = true, transient_local = true;  // of every writer
  };
  std::map<std::string, Seen> topics;
  std::map<std::string, std::string> services;  // name → kind
  std::set<std::string> nodes;
  for (const GraphEndpoint& e : graph_->endpoints()) {
    const core::RosName ros = core::ros_name_of(e.topic);
    if (ros.kind == core::TopicKind::Topic && types::find_type(e.type) != nullptr) {
      // Topics with only readers (controller/target before anyone commands) are advertised too,
      // as ROS 2's bridge does: a client sees every topic of the graph.
      auto [it, fresh] = topics.try_emplace(e.topic + '\n' + e.type, Seen{e.topic, e.type});
      if (e.writer) {
        ++it->second.writers;
        it->second.reliable = it->second.reliable && e.reliable;
        it->second.transient_local = it->second.transient_local && e.transient_local;
      }
    } else if (!e.writer && ros.kind == core::TopicKind::Request) {
      for (const ServiceKind& k : kServiceKinds) {
        if (e.type == k.request_dds_type && (params_.allow_rearm || ros.name != kRearmService)) {
          services[ros.name] = std::string(k.kind);
        }
      }
      constexpr std::string_view kList = "/list_parameters";
      if (ros.name.size() > kList.size() && ros.name.ends_with(kList)) {
        nodes.insert(ros.name.substr(0, ros.name.size() - kList.size()));
      }
    }
  }
  for (auto& [key, seen] : topics) {
    if (seen.writers == 0) seen.reliable = seen.transient_local = false;  // best effort matches any writer to come
  }
  // Channels: new topics advertised, vanished ones unadvertised, QoS changes re-subscribed.
  for (auto it = channels_.begin(); it != channels_.end();) {
    if (topics.contains(it->first)) {
      ++it;
      continue;
    }
    const std::uint32_t id = it->second.id;
    it->second.reader.reset();
    channel_keys_.erase(id);
    it = channels_.erase(it);
    server_->remove_channel(id);
  }
  for (const auto& [key, seen] : topics) {
    auto it = channels_.find(key);
    if (it == channels_.end()) {
      const types::TypeInfo* info = types::find_type(seen.type);
      ChannelEntry entry{0, seen.topic, seen.type, seen.reliable, seen.transient_local, nullptr};
      entry.id = server_->add_channel({0, core::ros_name_of(seen.topic).name, std::string(types::kCdrMessageEncoding),
                                       std::string(info->idl_name), std::string(info->omgidl_schema),
                                       std::string(types::kOmgIdlSchemaEncoding)});
      channel_keys_[entry.id] = key;
      channels_.emplace(key, std::move(entry));
    } else if (it->second.reliable != seen.reliable || it->second.transient_local != seen.transient_local) {
      it->second.reliable = seen.reliable;
      it->second.transient_local = seen.transient_local;
      if (it->second.reader) {
        it->second.reader.reset();
        subscribe_channel(it->second.id);  // a reliable reader does not match a best-effort writer
      }
    }
  }
  // Services.
  for (auto it = services_.begin(); it != services_.end();) {
    if (services.contains(it->first)) {
      ++it;
      continue;
    }
    {
      std::lock_guard lock(services_mutex_);
      services_by_id_.erase(it->second.id);
    }
    server_->remove_service(it->second.id);
    it = services_.erase(it);
  }
  for (const auto& [service, kind] : services) {
    if (services_.contains(service)) continue;
    const std::string type = "ddc_srvs/srv/" + kind;
    Service s;
    s.name = service;
    s.type = type;
    s.request = message_schema(type + "_Request");
    s.response = message_schema(type + "_Response");
    ServiceEntry entry{0, service, kind};
    {
      // Held across the advertisement: add_service() sends it to the clients at once, and a
      // client that calls right away (its call reaches call_service() on the worker thread)
      // must find the entry. Registered only afterwards, 3 calls in 20 were refused as "no
      // longer advertised". Lock order: services_mutex_, then the server's (never the reverse).
      std::lock_guard lock(services_mutex_);
      entry.id = server_->add_service(s);
      services_by_id_[entry.id] = entry;
    }
    services_[service] = entry;
  }
  std::lock_guard lock(nodes_mutex_);
  nodes_.assign(nodes.begin(), nodes.end());
}

void FoxgloveBridgeNode::subscribe_channel(std::uint32_t channel) {
  const auto key = channel_keys_.find(channel);
  if (key == channel_keys_.end() || !server_) return;
  ChannelEntry& entry = channels_.at(key->second);
  if (entry.reader) return;
  const core::QosProfile qos{"foxglove_bridge",
                             entry.reliable ? core::Reliability::Reliable : core::Reliability::BestEffort,
                             entry.transient_local ? core::Durability::TransientLocal : core::Durability::Volatile,
                             entry.transient_local ? 1 : 10};
  std::shared_ptr<Server> server = server_;
  const bool sim = use_sim_time();
  try {
    entry.reader = std::make_shared<core::RawSubscription>(
        raw_context_, entry.dds_topic, entry.dds_type, qos, [this, server, channel, sim](const core::RawSample& s) {
          // With the time capability, receive times come from the same clock as the time messages.
          const std::int64_t t = sim ? now_ns() : s.reception_timestamp_ns;
          server->send_message(channel, static_cast<std::uint64_t>(std::max<std::int64_t>(t, 0)), s.data);
        });
  } catch (const std::exception& e) {
    log().error("cannot subscribe to " + entry.dds_topic + ": " + e.what());
  }
}

void FoxgloveBridgeNode::unsubscribe_channel(std::uint32_t channel) {
  const auto key = channel_keys_.find(channel);
  if (key == channel_keys_.end()) return;
  channels_.at(key->second).reader.reset();
}

// --- parameters ------------------------------------------------------------------------------

std::vector<std::string> FoxgloveBridgeNode::parameter_nodes() const {
  std::lock_guard lock(nodes_mutex_);
  return nodes_;
}

void FoxgloveBridgeNode::on_parameter_event(const rcl_interfaces::msg::ParameterEvent& event) {
  if (!server_) return;
  // ROS 2 names the node fully qualified ("/controller").
  const std::string node = event.node().starts_with('/') ? event.node().substr(1) : event.node();
  json updates = json::array();
  for (const auto* list : {&event.new_parameters(), &event.changed_parameters()}) {
    for (const auto& p : *list) {
      try {
        updates.push_back(parameter_to_json(join_parameter_name(node, p.name()), core::from_msg(p.value())));
      } catch (const std::exception&) {
        // A value this bridge cannot represent (byte arrays): not forwarded.
      }
    }
  }
  if (!updates.empty()) server_->publish_parameter_updates(updates);
}

namespace {
using ClientCache = std::map<std::string, std::shared_ptr<void>>;

/// The cached client of @p service (made on first use).
template <class Req, class Rep>
std::shared_ptr<core::Client<Req, Rep>> cached_client(core::Node& node, ClientCache& cache, const std::string& service) {
  auto& slot = cache[service];
  if (!slot) slot = node.create_client<Req, Rep>(service);
  return std::static_pointer_cast<core::Client<Req, Rep>>(slot);
}

/// Blocking calls to one node's parameter services (worker thread only).
class ParameterCalls {
 public:
  ParameterCalls(core::Node& node, ClientCache& cache, const std::string& target, std::chrono::nanoseconds timeout)
      : node_(node), cache_(cache), target_(target), timeout_(timeout) {}

  std::vector<std::string> list() {
    srv::ListParameters_Request request;
    const auto reply = cached_client<srv::ListParameters_Request, srv::ListParameters_Response>(
                           node_, cache_, target_ + "/list_parameters")->call(request, timeout_);
    return reply.result().names();
  }
  std::vector<rcl_interfaces::msg::ParameterValue> get(const std::vector<std::string>& names) {
    srv::GetParameters_Request request;
    request.names(names);
    const auto reply = cached_client<srv::GetParameters_Request, srv::GetParameters_Response>(
                           node_, cache_, target_ + "/get_parameters")->call(request, timeout_);
    if (reply.values().size() != names.size()) throw core::ServiceError(target_ + " sent a malformed get_parameters reply");
    return reply.values();
  }
  rcl_interfaces::msg::SetParametersResult set(const std::vector<rcl_interfaces::msg::Parameter>& parameters) {
    srv::SetParametersAtomically_Request request;
    request.parameters(parameters);
    return cached_client<srv::SetParametersAtomically_Request, srv::SetParametersAtomically_Response>(
               node_, cache_, target_ + "/set_parameters_atomically")->call(request, timeout_).result();
  }

 private:
  core::Node& node_;
  ClientCache& cache_;
  std::string target_;
  std::chrono::nanoseconds timeout_;
};

/// The requested names grouped by node, in request order.
std::map<std::string, std::vector<std::string>> by_node(const std::vector<std::string>& full_names,
                                                        std::vector<std::string>& errors) {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& full : full_names) {
    try {
      const ParameterName n = split_parameter_name(full);
      out[n.node].push_back(n.parameter);
    } catch (const ProtocolError& e) {
      errors.emplace_back(e.what());
    }
  }
  return out;
}
}  // namespace

void FoxgloveBridgeNode::get_parameters(ClientId client, const GetParameters& request) {
  std::vector<std::string> errors;
  std::map<std::string, std::vector<std::string>> wanted;
  if (request.names.empty()) {
    for (const auto& n : parameter_nodes()) wanted[n];
  } else {
    wanted = by_node(request.names, errors);
  }
  json values = json::array();
  for (auto& [node, names] : wanted) {
    try {
      ParameterCalls calls(*this, clients_, node, seconds(params_.call_timeout_s));
      if (request.names.empty()) names = calls.list();
      if (names.empty()) continue;
      const auto got = calls.get(names);
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (got[i].type() == 0) continue;  // not declared: left out, as ROS 2's bridge does
        try {
          values.push_back(parameter_to_json(join_parameter_name(node, names[i]), core::from_msg(got[i])));
        } catch (const std::exception&) {
        }
      }
    } catch (const std::exception& e) {
      errors.push_back("getParameters: node " + node + ": " + e.what());
    }
  }
  for (const auto& e : errors) server_->send_status(client, StatusLevel::Warning, e);
  server_->send_parameter_values(client, values, request.id);
}

void FoxgloveBridgeNode::set_parameters(ClientId client, const SetParameters& request) {
  std::vector<std::string> errors;
  std::map<std::string, std::vector<const ParameterJson*>> wanted;
  std::vector<std::string> all_names;
  for (const auto& p : request.parameters) {
    try {
      wanted[split_parameter_name(p.name).node].push_back(&p);
      all_names.push_back(p.name);
    } catch (const ProtocolError& e) {
      errors.emplace_back(std::string("setParameters: ") + e.what());
    }
  }
  json values = json::array();
  for (const auto& [node, list] : wanted) {
    try {
      ParameterCalls calls(*this, clients_, node, seconds(params_.call_timeout_s));
      std::vector<std::string> names;
      for (const auto* p : list) names.push_back(split_parameter_name(p->name).parameter);
      const auto current = calls.get(names);
      // Converted to the declared types first: one bad value sets nothing on this node (atomic).
      std::vector<rcl_interfaces::msg::Parameter> parameters;
      for (std::size_t i = 0; i < list.size(); ++i) {
        parameters.push_back(core::to_msg(core::Parameter{
            names[i], parameter_from_json(*list[i], static_cast<core::ParameterType>(current[i].type()))}));
      }
      const auto result = calls.set(parameters);
      if (!result.successful()) errors.push_back("setParameters: /" + node + ": " + result.reason());
      const auto now = calls.get(names);
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (now[i].type() != 0) values.push_back(parameter_to_json(list[i]->name, core::from_msg(now[i])));
      }
    } catch (const std::exception& e) {
      const std::string text = e.what();
      errors.push_back(text.starts_with("setParameters") ? text : "setParameters: /" + node + ": " + text);
    }
  }
  for (const auto& e : errors) server_->send_status(client, StatusLevel::Error, e);
  // The values after the set, so the client shows what the nodes hold (also after a rejection).
  server_->send_parameter_values(client, values, request.id);
}

// --- services --------------------------------------------------------------------------------

namespace {
template <class Req, class Rep>
std::vector<std::uint8_t> forward_call(core::Node& node, ClientCache& cache, const std::string& service,
                                       const std::vector<std::uint8_t>& cdr, std::chrono::nanoseconds timeout) {
  typename types::PubSubTypeOf<Req>::type type;
  Req request;
  if (!core::deserialize_raw(type, cdr, &request)) {
    throw std::runtime_error("the request payload is not a CDR-encoded " + std::string(type.getName()));
  }
  // The client's RequestId, whatever it sent, is replaced by the runtime's client.
  Rep reply = cached_client<Req, Rep>(node, cache, service)->call(std::move(request), timeout);
  return serialize(reply);
}
}  // namespace

void FoxgloveBridgeNode::call_service(ClientId client, const ServiceCallRequest& request) {
  ServiceEntry entry;
  bool known = false;
  {
    std::lock_guard lock(services_mutex_);
    const auto it = services_by_id_.find(request.service_id);
    if (it != services_by_id_.end()) {
      entry = it->second;
      known = true;
    }
  }
  if (!known) {
    server_->send_service_failure(client, request.service_id, request.call_id, "service is no longer advertised");
    return;
  }
  try {
    const auto timeout = seconds(params_.call_timeout_s);
    std::vector<std::uint8_t> reply;
    if (entry.kind == "Trigger") {
      reply = forward_call<srv::Trigger_Request, srv::Trigger_Response>(*this, clients_, entry.name, request.payload, timeout);
    } else if (entry.kind == "Record") {
      reply = forward_call<srv::Record_Request, srv::Record_Response>(*this, clients_, entry.name, request.payload, timeout);
    } else {
      reply = forward_call<srv::Train_Request, srv::Train_Response>(*this, clients_, entry.name, request.payload, timeout);
    }
    log().info("client " + std::to_string(client) + " called " + entry.name);
    server_->send_service_response(client, request.service_id, request.call_id, types::kCdrMessageEncoding, reply);
  } catch (const std::exception& e) {
    server_->send_service_failure(client, request.service_id, request.call_id, entry.name + ": " + e.what());
  }
}

// --- diagnostics -----------------------------------------------------------------------------

void FoxgloveBridgeNode::update_diagnostic() {
  if (!server_) return;
  const auto stats = server_->client_stats();
  std::uint64_t dropped = 0;
  for (const auto& s : stats) dropped += s.dropped_frames;
  std::size_t subscribed = 0;
  for (const auto& [key, c] : channels_) subscribed += c.reader ? 1 : 0;
  set_diagnostic(core::DiagnosticLevel::Ok, "serving ws://" + params_.address + ":" + std::to_string(bound_port_.load()),
                 {{"clients", std::to_string(stats.size())},
                  {"channels", std::to_string(channels_.size())},
                  {"subscribed_channels", std::to_string(subscribed)},
                  {"services", std::to_string(services_.size())},
                  {"dropped_frames", std::to_string(dropped)}});
}

}  // namespace ddc::foxglove
