#include "ddc/dataset_recorder/dataset_recorder_node.hpp"

#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "ddc/core/runtime/convert.hpp"
#include "ddc/dataset_recorder/messages.hpp"
#include "ddc/types/registry.hpp"

namespace ddc::dataset_recorder {
namespace {

/// Reader history of every recorded topic. The recorder's callbacks share the executor with
/// the metadata rewrite, whose fsync can block for tens of ms on a loaded disk; with the
/// topics' usual depths (5 or 10) samples arriving meanwhile were dropped without a trace
/// (7 joint commands in a row once). 1000 samples hold 5 s of the fastest topic (200 Hz).
constexpr std::int32_t kRecordDepth = 1000;


/// Wall time [ns since the Unix epoch]: names sessions after when they were recorded, also
/// under sim time.
std::int64_t wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}


using core::ParameterSpec;
using RecordRequest = ddc_srvs::srv::Record_Request;
using RecordResponse = ddc_srvs::srv::Record_Response;

std::chrono::nanoseconds from_seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

/// A callback for the CSV path: deserializes the raw sample into Msg (a sample that does not
/// decode is skipped: it cannot have come from a writer of the type).
template <class Msg, class F>
std::function<void(std::int64_t, const core::RawSample&)> typed(F f) {
  auto type = std::make_shared<typename types::PubSubTypeOf<Msg>::type>();
  return [type, f](std::int64_t now, const core::RawSample& s) {
    Msg m;
    if (core::deserialize_raw(*type, s.data, &m)) f(now, m);
  };
}

constexpr std::string_view kTransitionEventSuffix = "/transition_event";

RecordResponse reply(const RecordRequest& request, bool success, std::string reason, std::string session_dir) {
  RecordResponse r;
  r.id(request.id());
  r.success(success);
  r.reason(std::move(reason));
  r.session_dir(std::move(session_dir));
  return r;
}

}  // namespace

/// Hands writer discoveries of the recording participant to the node.
class DatasetRecorderNode::DiscoveryListener : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(DatasetRecorderNode& node) : node_(node) {}
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    node_.on_writer_discovered(info.info.topicName().to_string(), info.info.typeName().to_string());
  }

 private:
  DatasetRecorderNode& node_;
};

DatasetRecorderNode::DatasetRecorderNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)), discovery_listener_(std::make_unique<DiscoveryListener>(*this)) {
  declare_parameters();
}

DatasetRecorderNode::~DatasetRecorderNode() {
  stop();  // no callback may run while the members go
  stop_io();
  release();
  close_recording_participant();
}

void DatasetRecorderNode::declare_parameters() {
  declare<std::string>(ParameterSpec("root_dir", "directory that receives the session directories (created if missing)"),
                       "datasets");
  declare<std::string>(ParameterSpec("session_prefix", "prepended to the UTC time in session names")
                           .constraints("letters, digits, '_', '-', '.'"),
                       "");
  declare<std::string>(ParameterSpec("source", "what produced the data, written to metadata.yaml")
                           .constraints("one of plant_sim, robot"),
                       "plant_sim");
  declare<bool>(ParameterSpec("auto_start", "start a session on activate (else wait for ~/record start)"), true);
  declare<double>(ParameterSpec("control_period_s", "control period [s]: dt of the stream's acceleration and "
                                                    "ankle-velocity differences")
                      .range(0.001, 10.0),
                  0.2);
  declare<double>(ParameterSpec("max_state_age_s", "a vehicle/state older than this at a command's stamp is "
                                                   "missing: no stream row [s]")
                      .range(0.001, 60.0),
                  0.5);
  declare<double>(ParameterSpec("gap_periods", "commands further apart than this many control periods restart "
                                               "the stream's differences [periods]")
                      .range(1.0, 1000.0),
                  2.0);
  declare<double>(ParameterSpec("metadata_period_s", "metadata.yaml rewrite period while recording [s]")
                      .range(0.1, 3600.0),
                  5.0);
  declare<double>(ParameterSpec("status_period_s", "recorder/status publish period [s]").range(0.01, 60.0), 1.0);
  declare<std::string>(ParameterSpec("controller_params_file",
                                     "controller parameter file whose values go into metadata.yaml; '' = none"),
                       "");
  declare<std::string>(ParameterSpec("controller_node_name", "node key to read in controller_params_file"),
                       "controller");
  declare<std::int64_t>(ParameterSpec("coverage.horizon", "metadata coverage: window t exists for t < rows - horizon, "
                                                          "as the trainer's horizon N [control ticks]")
                            .integer_range_of(1, 1000),
                        30);
  declare<std::int64_t>(ParameterSpec("coverage.history_ticks", "metadata coverage: first window at t = this, "
                                                                "max(past_commands, past_speeds) of the trainer [ticks]")
                            .integer_range_of(0, 100),
                        0);
  declare<bool>(ParameterSpec("mcap", "write session.mcap (every recorded topic, clock, diagnostics, transition "
                                      "events; CDR as received, omgidl schemas)"),
                true);
  declare<bool>(ParameterSpec("csv", "write the per-topic CSVs and stream.csv (false: session.mcap and "
                                     "metadata.yaml only)"),
                true);
  declare<double>(ParameterSpec("mcap_clock_period_s", "session.mcap keeps at most one clock sample per this much "
                                                       "node time (0 = every sample) [s]")
                      .range(0.0, 10.0),
                  0.01);
  declare<double>(ParameterSpec("mcap_chunk_duration_s", "an MCAP chunk is closed after this much log time, so a "
                                                         "kill loses at most this much [s]")
                      .range(0.01, 600.0),
                  1.0);
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_configure(State) {
  try {
    RecorderOptions o;
    o.root_dir = get<std::string>("root_dir");
    o.session_prefix = get<std::string>("session_prefix");
    o.source = get<std::string>("source");
    o.stream.control_period_s = get<double>("control_period_s");
    o.stream.max_state_age_s = get<double>("max_state_age_s") * timeout_scale();
    o.stream.gap_periods = get<double>("gap_periods");
    o.metadata_period_s = get<double>("metadata_period_s");
    o.coverage.horizon = static_cast<int>(get<std::int64_t>("coverage.horizon"));
    o.coverage.history_ticks = static_cast<int>(get<std::int64_t>("coverage.history_ticks"));
    o.write_csv = get<bool>("csv");
    o.write_mcap = get<bool>("mcap");
    if (!o.write_csv && !o.write_mcap) throw RecorderError("csv = false and mcap = false: nothing would be recorded");
    o.mcap.chunk_duration_ns = static_cast<std::uint64_t>(from_seconds(get<double>("mcap_chunk_duration_s")).count());
    o.mcap.library = "ddc-drive dataset_recorder";
    write_mcap_ = o.write_mcap;
    clock_period_ns_ = from_seconds(get<double>("mcap_clock_period_s")).count();
    o.controller_params_file = get<std::string>("controller_params_file");
    if (!o.controller_params_file.empty()) {
      o.controller_parameters = load_node_parameters(o.controller_params_file, get<std::string>("controller_node_name"));
    }
    for (const std::string& name : parameters().list()) {
      o.recorder_parameters.emplace_back(name, core::to_string(parameters().get(name)));
    }
    recorder_ = std::make_unique<Recorder>(std::move(o));
    recorder_->set_failure_handler([this](const std::string& reason) { on_write_failure(reason); });
    auto_start_ = get<bool>("auto_start");
    status_period_ = from_seconds(get<double>("status_period_s"));
    status_publisher_ = create_publisher<ddc_msgs::msg::RecorderStatus>("recorder/status", core::qos::kEvent);
    record_service_ = create_service<RecordRequest, RecordResponse>(
        "~/record", [this](const RecordRequest& r) { return on_record(r); });
    open_recording_participant();
  } catch (const std::exception& e) {
    release();
    close_recording_participant();
    log().error(std::string("configure failed: ") + e.what());
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  failure_.reset();
  log().info("configured: sessions under " + get<std::string>("root_dir"));
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

std::string DatasetRecorderNode::marker_path() const {
  return (std::filesystem::path(get<std::string>("root_dir")) / ".recording").string();
}

void DatasetRecorderNode::remove_marker() const {
  std::error_code ignored;
  std::filesystem::remove(marker_path(), ignored);
}

std::string DatasetRecorderNode::start_session() {
  const std::string dir = recorder_->start(now_ns(), wall_now_ns());
  failure_.reset();
  try {
    write_file_atomically(marker_path(), dir + "\n");
  } catch (const std::exception& e) {
    // Recording goes on; only a resume after a crash is lost.
    log().warn(std::string("cannot leave the recording marker (no resume after a crash): ") + e.what());
  }
  return dir;
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_activate(State) {
  // A marker left behind: the previous process died while recording. Resume in a new session.
  resumed_from_.clear();
  bool resume = false;
  if (std::ifstream marker(marker_path()); marker) {
    std::getline(marker, resumed_from_);
    resume = true;
  }
  if (auto_start_ || resume) {
    try {
      const std::string dir = start_session();
      if (resume) {
        log().warn("resumed recording in " + dir + ": the previous recorder process died recording " + resumed_from_ +
                   " (that session's files hold what it wrote; its metadata still says recording)");
      }
      log().info("recording " + dir);
    } catch (const std::exception& e) {
      if (auto_start_) {
        log().error(std::string("activate failed: ") + e.what());
        set_transition_reason(e.what());
        return CallbackReturn::Failure;
      }
      // Only the resume failed (a full disk): active and idle, saying why.
      remove_marker();
      on_write_failure(std::string("resume after a crash failed: ") + e.what());
    }
  }
  // The readers exist since configure (discovered, matched): from here on their samples are
  // written, with no discovery delay after the activate.
  last_clock_ns_ = 0;
  active_ = true;
  status_timer_ = create_timer(status_period_, [this] {
    recorder_->tick(now_ns());
    report("idle");  // diagnostics with the current counts, and recorder/status
  });
  report("active");
  return CallbackReturn::Success;
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_deactivate(State) {
  stop_io();
  stop_session();
  report("inactive");
  return CallbackReturn::Success;
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_cleanup(State) {
  release();
  close_recording_participant();
  return CallbackReturn::Success;
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_shutdown(State) {
  stop_io();
  stop_session();
  release();
  close_recording_participant();
  return CallbackReturn::Success;
}

DatasetRecorderNode::CallbackReturn DatasetRecorderNode::on_error(State) {
  stop_io();
  stop_session();
  release();
  close_recording_participant();
  return CallbackReturn::Success;
}

void DatasetRecorderNode::stop_io() {
  active_ = false;  // the readers stay (configured); what they take now is dropped
  status_timer_.reset();
  last_clock_ns_ = 0;
}

void DatasetRecorderNode::open_recording_participant() {
  core::ContextOptions recording = context().options();
  recording.name += "_recording";
  // The node's own identity (or none): the keystore has no enclave named "<node>_recording".
  recording.security = context().enclave();
  recording.security_from_environment = false;
  recording.discovery_listener = discovery_listener_.get();
  recording_context_ = core::Context::create(std::move(recording));
  Recorder* r = recorder_.get();
  using namespace ddc_msgs::msg;
  record_raw("vehicle/state", "ddc_msgs/msg/VehicleState", core::qos::kSensor,
             typed<VehicleState>([r](std::int64_t now, const VehicleState& m) { r->on_vehicle_state(now, from_msg(m)); }));
  record_raw("musashi/joint_state", "ddc_msgs/msg/JointState", core::qos::kSensor,
             typed<JointState>([r](std::int64_t now, const JointState& m) { r->on_joint_state(now, from_msg(m)); }));
  record_raw("musashi/joint_command", "ddc_msgs/msg/JointCommand", core::qos::kCommand,
             typed<JointCommand>([r](std::int64_t now, const JointCommand& m) { r->on_joint_command(now, from_msg(m)); }));
  record_raw("controller/target", "ddc_msgs/msg/ControllerTarget", core::qos::kCommand,
             typed<ControllerTarget>(
                 [r](std::int64_t now, const ControllerTarget& m) { r->on_controller_target(now, from_msg(m)); }));
  record_raw("controller/status", "ddc_msgs/msg/ControllerStatus", core::qos::kSensor,
             typed<ControllerStatus>(
                 [r](std::int64_t now, const ControllerStatus& m) { r->on_controller_status(now, from_msg(m)); }));
  if (write_mcap_) {
    record_raw("clock", "rosgraph_msgs/msg/Clock", core::qos::kClock, nullptr);
    record_raw("diagnostics", "diagnostic_msgs/msg/DiagnosticArray", core::qos::kEvent, nullptr);
  }
}

// Called after release(): the node's own endpoints (in the node's participant) go first. Fast DDS
// 2.9.1 can crash when a participant deletes an endpoint soon after another participant of the
// same process was deleted (its builtin writer still points at the gone participant's builtin
// reader: eProsima/Fast-DDS#5034, fixed in later releases), so the recording participant, which
// only this node uses, is the last thing to go.
void DatasetRecorderNode::close_recording_participant() {
  active_ = false;
  raw_.clear();  // no callback after this; then the participant goes
  raw_topics_.clear();
  recording_context_.reset();
}

void DatasetRecorderNode::record_raw(const std::string& topic, std::string_view type, const core::QosProfile& qos,
                                     std::function<void(std::int64_t, const core::RawSample&)> on_sample) {
  const types::TypeInfo* info = types::find_type(type);
  if (info == nullptr) throw RecorderError("type " + std::string(type) + " of " + topic + " is not registered");
  RawTopic t;
  t.topic = topic;
  t.schema_name = info->idl_name;
  t.schema_encoding = types::kOmgIdlSchemaEncoding;
  t.schema = info->omgidl_schema;
  t.message_encoding = types::kCdrMessageEncoding;
  t.metadata = {{"dds_topic", core::dds_topic_name(topic)},
                {"dds_type", std::string(info->dds_name)},
                {"qos", std::string(qos.name)},
                {"log_time", "node clock at reception"},
                {"publish_time", use_sim_time() ? "= log_time (sim time)" : "DDS source timestamp"}};
  raw_topics_[topic] = std::move(t);
  const RawTopic* described = &raw_topics_[topic];
  const bool is_clock = topic == "clock";
  raw_[topic] = std::make_shared<core::RawSubscription>(
      recording_context_, core::dds_topic_name(topic), type, qos.with_depth(kRecordDepth),
      [this, described, is_clock, on_sample = std::move(on_sample)](const core::RawSample& s) {
        if (!active_) return;  // configured or inactive: nothing is recorded, nor remembered
        const std::int64_t now = now_ns();
        if (is_clock) {
          // Sim time going back (a restart) records again at once.
          if (last_clock_ns_ != 0 && now >= last_clock_ns_ && now - last_clock_ns_ < clock_period_ns_) return;
          last_clock_ns_ = now;
        }
        if (write_mcap_) recorder_->on_raw_sample(*described, now, use_sim_time() ? now : s.source_timestamp_ns, s.data);
        if (on_sample) on_sample(now, s);
      },
      &executor());
}

void DatasetRecorderNode::on_writer_discovered(const std::string& dds_topic, const std::string& type_name) {
  // DDS thread: no DDS calls here. The executor creates the reader in any configured state, so
  // a node found while this one is inactive is recorded from the next activate on (and drops
  // the request when the participant is gone by then: cleaned up).
  const core::RosName name = core::ros_name_of(dds_topic);
  if (name.kind != core::TopicKind::Topic || name.name.size() <= kTransitionEventSuffix.size() ||
      name.name.compare(name.name.size() - kTransitionEventSuffix.size(), kTransitionEventSuffix.size(),
                        kTransitionEventSuffix) != 0) {
    return;
  }
  const types::TypeInfo* info = types::find_type("ddc_msgs/msg/TransitionEvent");
  if (info == nullptr || type_name != info->dds_name) return;
  executor().post([this, topic = name.name] {
    if (!recording_context_ || !write_mcap_ || raw_.count(topic) != 0) return;
    try {
      record_raw(topic, "ddc_msgs/msg/TransitionEvent", core::qos::kEvent, nullptr);
    } catch (const std::exception& e) {
      log().warn("cannot record " + topic + ": " + e.what());
    }
  });
}

void DatasetRecorderNode::stop_session() {
  if (!recorder_ || !recorder_->recording()) return;
  const std::string dir = recorder_->stats().session_dir;
  const control::Coverage coverage = recorder_->coverage();  // stop() adds no rows
  remove_marker();
  try {
    recorder_->stop(now_ns());
    log().info("closed " + dir);
    log_coverage(coverage);
  } catch (const std::exception& e) {
    on_write_failure(e.what());
  }
}

void DatasetRecorderNode::log_coverage(const control::Coverage& coverage) const {
  // One log line per table line: the logger escapes newlines inside a message.
  log().info("stream coverage (rows by speed band and command bin, windows of horizon " +
             std::to_string(get<std::int64_t>("coverage.horizon")) + "):");
  std::istringstream table(coverage.to_text());
  for (std::string line; std::getline(table, line);) log().info("  " + line);
}

void DatasetRecorderNode::release() {
  record_service_.reset();
  recorder_.reset();  // closes a session still open (destructor)
  status_publisher_.reset();
}

RecordResponse DatasetRecorderNode::on_record(const RecordRequest& request) {
  if (!recorder_) return reply(request, false, "dataset_recorder is not configured", "");
  const std::string& command = request.command();
  try {
    if (command == "start") {
      if (state() != core::State::Active) return reply(request, false, "start: the node is not active", "");
      if (recorder_->recording()) {
        return reply(request, false, "start: already recording", recorder_->stats().session_dir);
      }
      const std::string dir = start_session();
      log().info("recording " + dir);
      report("recording");
      return reply(request, true, "", dir);
    }
    if (command == "stop") {
      if (!recorder_->recording()) return reply(request, true, "no session was recording", "");
      stop_session();
      report("stopped");
      return reply(request, !failure_.has_value(), failure_.value_or(""), "");
    }
    if (command == "split") {
      if (!recorder_->recording()) return reply(request, false, "split: no session is recording", "");
      const std::string closed = recorder_->stats().session_dir;
      const control::Coverage coverage = recorder_->coverage();
      const std::string dir = recorder_->split(now_ns(), wall_now_ns());
      write_file_atomically(marker_path(), dir + "\n");
      log().info("split: closed " + closed);
      log_coverage(coverage);
      log().info("split: recording " + dir);
      report("split");
      return reply(request, true, "", dir);
    }
  } catch (const std::exception& e) {
    on_write_failure(e.what());
    return reply(request, false, command + ": " + e.what(), "");
  }
  return reply(request, false, "command = '" + command + "': must be start, stop or split", "");
}

void DatasetRecorderNode::on_write_failure(const std::string& reason) {
  failure_ = reason;
  remove_marker();  // the session is closed: nothing to resume
  log().error("session closed after a write error: " + reason);
  report("write error");
}

void DatasetRecorderNode::publish_status() {
  if (!recorder_ || !status_publisher_) return;
  const RecorderStats s = recorder_->stats();
  ddc_msgs::msg::RecorderStatus m;
  m.stamp(now());
  m.session_dir(s.session_dir);
  m.samples(s.samples);
  m.bytes(s.bytes);
  m.errors(s.errors);
  status_publisher_->publish(m);
}

void DatasetRecorderNode::report(const std::string& event) {
  if (!recorder_) return;
  const RecorderStats s = recorder_->stats();
  std::vector<std::pair<std::string, std::string>> values = {
      {"session_dir", s.session_dir},
      {"samples", std::to_string(s.samples)},
      {"stream_rows", std::to_string(s.stream_rows)},
      {"stream_skipped", std::to_string(s.stream_skipped)},
      {"bytes", std::to_string(s.bytes)},
      {"errors", std::to_string(s.errors)},
      {"sessions", std::to_string(s.sessions)},
      {"resumed_from", resumed_from_}};
  if (failure_) {
    set_diagnostic(core::DiagnosticLevel::Error, "session closed after a write error: " + *failure_, std::move(values));
  } else {
    set_diagnostic(core::DiagnosticLevel::Ok, s.recording ? "recording " + s.session_dir : event, std::move(values));
  }
  if (state() == core::State::Active || state() == core::State::Activating) publish_status();
}

}  // namespace ddc::dataset_recorder
