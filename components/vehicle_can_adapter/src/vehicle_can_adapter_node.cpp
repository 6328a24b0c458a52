#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"

#include <algorithm>
#include <exception>
#include <string>
#include <utility>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/core/latency_trace.hpp"
#include "ddc/core/runtime/convert.hpp"

namespace ddc::vehicle_can_adapter {
namespace {

using namespace std::chrono_literals;
using core::ParameterSpec;

/// How long the reader blocks in one receive(): bounds how long deactivate waits for it.
constexpr auto kReceivePoll = 20ms;
constexpr auto kHealthPeriod = 1s;
/// Frames queued for a busy executor before the oldest are dropped (counted in the
/// diagnostics' frames_dropped_backlog): about 27 s of the COMS bus's 150 frames/s.
constexpr std::size_t kMaxQueuedFrames = 4096;

std::chrono::nanoseconds from_seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

core::DiagnosticLevel to_diagnostic(TrackerHealth::Level level) {
  switch (level) {
    case TrackerHealth::Level::kOk:
      return core::DiagnosticLevel::Ok;
    case TrackerHealth::Level::kWarn:
      return core::DiagnosticLevel::Warn;
    case TrackerHealth::Level::kError:
      return core::DiagnosticLevel::Error;
  }
  return core::DiagnosticLevel::Error;
}

ddc_msgs::msg::VehicleState to_msg(const VehicleStateSample& s) {
  ddc_msgs::msg::VehicleState m;
  m.stamp(core::to_time_msg(s.stamp.count()));
  m.speed_kmh(s.speed_kmh);
  m.accel_mps2(s.accel_mps2);
  m.accel_pedal(s.accel_pedal);
  m.motor_torque_nm(s.motor_torque_nm);
  m.valid(s.valid);
  const auto age_ms = std::chrono::duration_cast<std::chrono::milliseconds>(s.age).count();
  m.age_ms(static_cast<std::uint32_t>(std::clamp<std::int64_t>(age_ms, 0, UINT32_MAX)));
  return m;
}

/// Paces a log replay on the steady clock, @p rate times faster than recorded.
can::ReplayClock steady_replay_clock(double rate) {
  return can::ReplayClock{
      .now = [rate] {
        const auto t = std::chrono::steady_clock::now().time_since_epoch();
        return std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t.count()) * rate));
      },
      .sleep_for = [rate](std::chrono::nanoseconds d) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(d.count()) / rate)));
      }};
}

}  // namespace

VehicleCanAdapterNode::VehicleCanAdapterNode(std::shared_ptr<core::Context> context, core::NodeOptions options)
    : Node(std::move(context), std::move(options)) {
  declare_parameters();
}

VehicleCanAdapterNode::~VehicleCanAdapterNode() {
  stop();  // no callback may run while the members go
  stop_io();
}

void VehicleCanAdapterNode::declare_parameters() {
  declare<std::string>(ParameterSpec("transport", "CAN source: udp (cannelloni), socketcan (listen-only) or log (candump -L replay)")
                           .constraints("one of udp, socketcan, log"),
                       "udp");
  declare<std::string>(ParameterSpec("interface", "SocketCAN interface (transport = socketcan)"), "can0");
  declare<std::string>(ParameterSpec("udp.bind_host", "IPv4 address to receive cannelloni datagrams on (transport = udp)"),
                       "127.0.0.1");
  declare<std::int64_t>(ParameterSpec("udp.port", "UDP port to receive on (transport = udp)").integer_range_of(1, 65535),
                        20000);
  declare<std::int64_t>(
      ParameterSpec("udp.receive_buffer_bytes",
                    "socket receive buffer to ask for (transport = udp): datagrams arriving while it is full are lost "
                    "(the diagnostics' transport_datagrams_lost); the kernel caps it at net.core.rmem_max; 0 = kernel "
                    "default [bytes]")
          .integer_range_of(0, 64 << 20),
      1 << 20);
  declare<std::string>(ParameterSpec("log.file", "candump -L file to replay (transport = log)"), "");
  declare<std::string>(ParameterSpec("log.interface", "replay only records of this interface; empty = all"), "");
  declare<double>(ParameterSpec("log.rate", "replay speed: 1 = as recorded, 2 = twice as fast, 0 = as fast as read")
                      .range(0.0, 1000.0),
                  1.0);
  declare<std::string>(ParameterSpec("dbc_file", "DBC database of the vehicle bus"), "config/coms.dbc");
  declare<std::string>(ParameterSpec("checks_file", "rolling counter/checksum checks (YAML); empty = no checks"),
                       "config/coms_checks.yaml");
  declare<std::string>(ParameterSpec("speed_signal", "DBC signal of the vehicle speed [km/h]"), "WHEEL_SPEED");
  declare<std::string>(ParameterSpec("accel_pedal_signal", "DBC signal of the accelerator position"),
                       "ACCEL_PEDAL_POSITION");
  declare<double>(ParameterSpec("accel_pedal_scale", "accelerator signal unit → 0..1 (0.01 for %)").range(1e-9, 1e9),
                  0.01);
  declare<std::string>(ParameterSpec("motor_torque_signal", "DBC signal of the motor torque [Nm]"), "MOTOR_TORQUE");
  declare<double>(ParameterSpec("stale_timeout_s", "no speed frame for this long → valid = false, ERROR diagnostic [s]")
                      .range(0.001, 10.0),
                  0.1);
  declare<double>(ParameterSpec("accel_filter_tau_s", "low-pass time constant of the speed derivative [s]; 0 = none")
                      .range(0.0, 10.0),
                  0.1);
  declare<double>(ParameterSpec("max_speed_kmh", "a WHEEL_SPEED above this is implausible: frame dropped [km/h] "
                                                "(the COMS governor is 60 km/h); 0 = no check")
                      .range(0.0, 1000.0),
                  70.0);
  declare<double>(ParameterSpec("max_accel_mps2", "a speed change faster than this since the last accepted speed "
                                                  "(plus speed_slack_kmh) is implausible: frame dropped [m/s²]; 0 = no check")
                      .range(0.0, 1000.0),
                  10.0);
  declare<double>(ParameterSpec("speed_slack_kmh", "slack of the speed-jump check (quantization, noise, jitter) [km/h]")
                      .range(0.0, 100.0),
                  1.0);
  declare<double>(ParameterSpec("speed_frame_period_s",
                                "the speed message's send period: each speed frame since the last accepted one "
                                "allows max_accel_mps2 times this of change, however bunched the arrivals [s]; "
                                "-1 = the DBC's GenMsgCycleTime; 0 = arrival times only")
                      .range(-1.0, 10.0),
                  -1.0);
  declare<double>(ParameterSpec("watchdog_period_s", "staleness check period and invalid-state publish period [s]")
                      .range(0.001, 1.0),
                  0.02);
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_configure(State) {
  try {
    TransportConfig t;
    t.kind = parse_transport_kind(get<std::string>("transport"));
    t.interface = get<std::string>("interface");
    t.udp_bind_host = get<std::string>("udp.bind_host");
    t.udp_port = static_cast<std::uint16_t>(get<std::int64_t>("udp.port"));
    t.udp_receive_buffer_bytes = static_cast<int>(get<std::int64_t>("udp.receive_buffer_bytes"));
    t.log_file = get<std::string>("log.file");
    t.log_interface = get<std::string>("log.interface");
    if (t.kind == TransportKind::kLog && t.log_file.empty()) {
      throw TransportConfigError("log.file = '': transport = log needs a candump -L file");
    }
    if (t.kind == TransportKind::kSocketCan && t.interface.empty()) {
      throw TransportConfigError("interface = '': transport = socketcan needs an interface");
    }

    const std::string dbc_file = get<std::string>("dbc_file");
    if (dbc_file.empty()) throw TrackerConfigError("dbc_file = '': must name a DBC file");
    can::DbcDatabase database = can::load_dbc(dbc_file);
    // A quirk the parser read past (issue 13) is the user's to know: one line each, at configure.
    for (const can::DbcWarning& w : database.warnings) log().warn("DBC: " + w.text);
    const std::string checks_file = get<std::string>("checks_file");
    std::vector<can::CheckConfig> checks;
    if (!checks_file.empty()) checks = can::load_check_config(checks_file);

    TrackerOptions o;
    o.speed_signal = get<std::string>("speed_signal");
    o.accel_pedal_signal = get<std::string>("accel_pedal_signal");
    o.accel_pedal_scale = get<double>("accel_pedal_scale");
    o.motor_torque_signal = get<std::string>("motor_torque_signal");
    o.stale_timeout = from_seconds(get<double>("stale_timeout_s") * timeout_scale());
    o.accel_filter_tau_s = get<double>("accel_filter_tau_s");
    o.max_speed_kmh = get<double>("max_speed_kmh");
    o.max_accel_mps2 = get<double>("max_accel_mps2");
    o.speed_slack_kmh = get<double>("speed_slack_kmh");
    if (const double period = get<double>("speed_frame_period_s"); period >= 0) {
      o.speed_frame_period = from_seconds(period);  // the sender's period: sim time under sim time, unscaled
    }
    // The kernel's receive stamps and a log's times are wall time; under sim time only the node
    // clock matches the plant's rate.
    o.use_frame_timestamps = !use_sim_time();
    tracker_.emplace(can::DbcCodec(std::move(database), std::move(checks)), std::move(o));

    transport_config_ = std::move(t);
    log_rate_ = get<double>("log.rate");
    watchdog_period_ = from_seconds(get<double>("watchdog_period_s"));
    publisher_ = create_publisher<ddc_msgs::msg::VehicleState>("vehicle/state", core::qos::kSensor);
  } catch (const std::exception& e) {
    release();
    log().error(std::string("configure failed: ") + e.what());
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  log().info("configured: " + get<std::string>("transport") + " source, " + get<std::string>("dbc_file") +
             ", speed-jump check over " +
             (tracker_->speed_frame_period() > Nanos::zero()
                  ? std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(tracker_->speed_frame_period()).count()) +
                        " ms per speed frame or the arrival times, whichever is longer"
                  : std::string("the arrival times (no speed frame period)")));
  return CallbackReturn::Success;
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_activate(State) {
  try {
    std::optional<can::ReplayClock> clock;
    if (log_rate_ > 0) clock = steady_replay_clock(log_rate_);
    transport_ = open_receive_transport(transport_config_, std::move(clock));
  } catch (const std::exception& e) {
    log().error(std::string("activate failed: ") + e.what());
    set_transition_reason(e.what());
    return CallbackReturn::Failure;
  }
  tracker_->start(node_now());
  reported_level_.reset();
  transport_stats_ = {};  // a new transport counts from zero
  running_ = true;
  stop_reader_ = false;
  received_.reset();
  dispatcher_ = std::make_shared<core::detail::SampleDispatcher<ReceivedFrame>>(
      [this](ReceivedFrame& next) {
        if (!received_) return false;
        next = std::move(*received_);
        received_.reset();
        return true;
      },
      [this](const ReceivedFrame& r) {
#if DDC_LATENCY_TRACE
        trace_received_ns_ = r.received_ns;
#endif
        on_frame(r.frame, r.transport);
      },
      &executor(), core::Dispatch::InlineWhenIdle, kMaxQueuedFrames);
  reader_ = std::thread([this] { read_loop(); });
  watchdog_ = create_timer(watchdog_period_, [this] { on_watchdog(); });
  health_timer_ = create_timer(kHealthPeriod, [this] { report_health(); });
  report_health();
  return CallbackReturn::Success;
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_deactivate(State) {
  stop_io();
  set_diagnostic(core::DiagnosticLevel::Ok, "inactive");
  return CallbackReturn::Success;
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_cleanup(State) {
  release();
  return CallbackReturn::Success;
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_shutdown(State) {
  stop_io();
  release();
  return CallbackReturn::Success;
}

VehicleCanAdapterNode::CallbackReturn VehicleCanAdapterNode::on_error(State) {
  stop_io();
  release();
  return CallbackReturn::Success;
}

void VehicleCanAdapterNode::stop_io() {
  running_ = false;
  watchdog_.reset();
  health_timer_.reset();
  stop_reader_ = true;
  if (reader_.joinable()) reader_.join();
  dispatcher_.reset();  // a run still queued on the executor finds it gone
  if (transport_) transport_->close();
  transport_.reset();
}

void VehicleCanAdapterNode::release() {
  tracker_.reset();
  publisher_.reset();
}

void VehicleCanAdapterNode::read_loop() {
  try {
    while (!stop_reader_.load()) {
      can::ReceiveResult r = transport_->receive(kReceivePoll);
      if (r.ok()) {
        // Decoding runs serialised with the node's other callbacks, in arrival order; inline
        // when the executor is idle (no thread hop), else queued. Neither blocks this thread.
        ReceivedFrame received{r.frame, transport_->stats(), 0};
#if DDC_LATENCY_TRACE
        received.received_ns = core::trace::now_ns();
#endif
        received_ = std::move(received);
        dispatcher_->on_data();
      } else if (r.status == can::ReceiveStatus::kEndOfStream) {
        log().info("end of log " + transport_config_.log_file + "; the state goes stale");
        return;
      } else if (r.status == can::ReceiveStatus::kClosed) {
        return;
      }
    }
  } catch (const std::exception& e) {
    // An I/O error or a malformed log line: the source is gone, so the node errors out.
    std::string reason = std::string("CAN source failed: ") + e.what();
    log().error(reason);
    executor().post([this, reason = std::move(reason)] {
      if (running_) raise_error(reason);
    });
  }
}

void VehicleCanAdapterNode::on_frame(const can::CanFrame& frame, const can::TransportStats& transport) {
  if (!running_) return;
  transport_stats_ = transport;
  const std::uint64_t dropped_before = tracker_->counters().dropped();
  if (const auto sample = tracker_->on_frame(frame, node_now())) {
#if DDC_LATENCY_TRACE
    DDC_TRACE_AT(KernelReceive, sample->stamp.count(), core::trace::steady_from_realtime_ns(frame.timestamp.count()));
    DDC_TRACE_AT(UdpReceive, sample->stamp.count(), trace_received_ns_);
#endif
    DDC_TRACE(Decoded, sample->stamp.count());
    publisher_->publish(to_msg(*sample));
    DDC_TRACE(StateWritten, sample->stamp.count());
  }
  // Report the first drop at once rather than at the next periodic report.
  if (tracker_->counters().dropped() != dropped_before && reported_level_ == TrackerHealth::Level::kOk) {
    report_health();
  } else if (reported_level_ == TrackerHealth::Level::kError && !tracker_->stale()) {
    report_health();  // recovered
  }
}

void VehicleCanAdapterNode::on_watchdog() {
  if (!running_) return;
  const bool was_stale = tracker_->stale();
  if (const auto sample = tracker_->on_tick(node_now())) publisher_->publish(to_msg(*sample));
  if (tracker_->stale() && !was_stale) {
    report_health();
  }
}

void VehicleCanAdapterNode::report_health() {
  if (!tracker_) return;
  const TrackerHealth health = tracker_->assess(node_now());
  if (health.level != reported_level_) {
    const std::string line = "vehicle state: " + health.message;
    if (health.level == TrackerHealth::Level::kError) {
      log().error(line);
    } else if (health.level == TrackerHealth::Level::kWarn) {
      log().warn(line);
    } else {
      log().info(line);
    }
  }
  reported_level_ = health.level;
  const FrameCounters& c = tracker_->counters();
  set_diagnostic(to_diagnostic(health.level), health.message,
                 {{"frames_received", std::to_string(c.received)},
                  {"frames_used", std::to_string(c.used)},
                  {"speed_frames", std::to_string(c.speed_frames)},
                  {"checksum_errors", std::to_string(c.checksum_errors)},
                  {"counter_errors", std::to_string(c.counter_errors)},
                  {"length_errors", std::to_string(c.length_errors)},
                  {"implausible_speeds", std::to_string(c.implausible_speeds)},
                  {"frames_dropped", std::to_string(c.dropped())},
                  {"counter_jumps", std::to_string(c.counter_jumps)},
                  {"frames_lost", std::to_string(c.frames_lost)},
                  {"frames_ignored", std::to_string(c.ignored)},
                  {"stale_events", std::to_string(c.stale_events)},
                  // Below the bus: what the transport lost or rejected (cannelloni sequence gaps,
                  // a full socket buffer), so that a counter jump can be told from a bus fault.
                  {"transport_datagrams_lost", std::to_string(transport_stats_.lost)},
                  {"transport_malformed", std::to_string(transport_stats_.malformed)},
                  {"transport_out_of_order", std::to_string(transport_stats_.out_of_order)},
                  {"frames_dropped_backlog", std::to_string(dispatcher_ ? dispatcher_->dropped() : 0)},
                  {"valid", tracker_->stale() ? "false" : "true"}});
}

}  // namespace ddc::vehicle_can_adapter
