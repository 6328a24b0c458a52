// vehicle_can_adapter over loopback: COMS frames over cannelloni UDP and from a candump log in,
// vehicle/state and diagnostics out; its lifecycle and its parameter checks.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/can/cannelloni.hpp"
#include "ddc/can/candump.hpp"
#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"

namespace ddc::vehicle_can_adapter {
namespace {

using namespace std::chrono_literals;
using test::Collector;
using test::eventually;
using VehicleState = ddc_msgs::msg::VehicleState;
using DiagnosticArray = diagnostic_msgs::msg::DiagnosticArray;

// Domains 60–63, 69 and 167 are this file's (no other test uses them).
constexpr int kUdpDomain = 60;
constexpr int kLogDomain = 61;
constexpr int kLifecycleDomain = 62;
constexpr int kParameterDomain = 63;
constexpr int kShippedFileDomain = 69;
constexpr int kTransportLossDomain = 167;

constexpr auto kFramePeriod = 20ms;
constexpr int kPeriods = 20;
constexpr int kBadChecksumPeriod = 10;  // this period's speed frame has a corrupted checksum
constexpr double kStaleTimeoutS = 0.3;  // generous: the sender shares 2 cores with everything else
constexpr double kFilterTauS = 0.06;    // alpha = 0.25 per 20 ms frame
constexpr double kRampAccelMps2 = 5.0;

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

/// What the adapter should publish for period k.
struct Expected {
  double speed_kmh, accel_pedal, motor_torque_nm;
};
Expected expected(int k) {
  return {10.0 + k * kRampAccelMps2 * 3.6 * 0.02, (20.0 + k) / 100.0, 0.5 + 0.01 * k};
}

/// Plays the COMS ECU: per 20 ms period a pedal, a torque and a speed frame, with rolling
/// counters and checksums from config/coms.dbc and config/coms_checks.yaml.
class ComsEcu {
 public:
  std::vector<can::CanFrame> period(int k, std::chrono::nanoseconds t, bool corrupt_speed = false) {
    const Expected e = expected(k);
    std::vector<can::CanFrame> frames = {
        codec_.encode("COMS_ACCEL_PEDAL", {{"ACCEL_PEDAL_POSITION", e.accel_pedal * 100.0}, {"ACCEL_PEDAL_IDLE", 0}}),
        codec_.encode("COMS_MOTOR", {{"MOTOR_TORQUE", e.motor_torque_nm}, {"MOTOR_TORQUE_DEMAND", e.motor_torque_nm}}),
        codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", e.speed_kmh}, {"WHEEL_SPEED_STATUS", 0}}),
    };
    if (corrupt_speed) frames[2].data[3] ^= 0x5A;  // WHEEL_SPEED_CHECKSUM
    for (std::size_t i = 0; i < frames.size(); ++i) frames[i].timestamp = t + std::chrono::milliseconds(i);
    return frames;
  }

 private:
  can::DbcCodec codec_{can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml"))};
};

std::uint16_t free_udp_port() {
  can::UdpTransport probe({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
  return probe.local_port();
}

using ddc::test::param;

std::vector<core::ParameterOverride> base_params() {
  return {param("dbc_file", config("coms.dbc")), param("checks_file", config("coms_checks.yaml")),
          param("stale_timeout_s", kStaleTimeoutS), param("accel_filter_tau_s", kFilterTauS)};
}

std::shared_ptr<VehicleCanAdapterNode> make_adapter(std::shared_ptr<core::Context> context, const std::string& name,
                                                    std::vector<core::ParameterOverride> extra) {
  auto params = base_params();
  params.insert(params.end(), extra.begin(), extra.end());
  return core::make_node<VehicleCanAdapterNode>(std::move(context), core::NodeOptions{name, params});
}

std::vector<VehicleState> valid_samples(Collector<VehicleState>& c) {
  std::vector<VehicleState> out;
  for (const auto& s : c.samples()) {
    if (s.valid()) out.push_back(s);
  }
  return out;
}

/// The periods whose speed frame is good, in order.
std::vector<int> good_periods() {
  std::vector<int> ks;
  for (int k = 0; k < kPeriods; ++k) {
    if (k != kBadChecksumPeriod) ks.push_back(k);
  }
  return ks;
}

void expect_samples_match_periods(const std::vector<VehicleState>& samples, const std::vector<int>& periods) {
  ASSERT_EQ(samples.size(), periods.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Expected e = expected(periods[i]);
    EXPECT_NEAR(samples[i].speed_kmh(), e.speed_kmh, 1e-9) << "sample " << i;
    EXPECT_NEAR(samples[i].accel_pedal(), e.accel_pedal, 1e-9) << "sample " << i;
    EXPECT_NEAR(samples[i].motor_torque_nm(), e.motor_torque_nm, 1e-9) << "sample " << i;
  }
}

bool has_node_status(const DiagnosticArray& a, const std::string& node, const std::string& key, const std::string& value) {
  for (const auto& s : a.status()) {
    if (s.name() == node && test::diagnostic_value(s, key) == value) return true;
  }
  return false;
}

/// The probe's reader matching a topic does not mean the node's writer has matched it yet: a
/// best-effort sample sent before that is lost (the first frames of a test were, under load).
/// A diagnostics sample from the configured node shows its writers reach the probe.
bool node_reaches_probe(Collector<DiagnosticArray>& diagnostics, const std::string& node) {
  return diagnostics.wait_for([&](const auto& a) { return has_node_status(a, node, "state", "inactive"); },
                              test::kDiscoveryTimeout)
      .has_value();
}

bool has_node_level(const DiagnosticArray& a, const std::string& node, std::uint8_t level) {
  for (const auto& s : a.status()) {
    if (s.name() == node && s.level() == level) return true;
  }
  return false;
}

class UdpSender {
 public:
  explicit UdpSender(std::uint16_t port)
      : transport_({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "127.0.0.1", .remote_port = port}) {}
  /// Sends periods [from, to) at the frame rate.
  void send(ComsEcu& ecu, int from, int to) {
    for (int k = from; k < to; ++k) {
      for (const auto& f : ecu.period(k, 0ns, k == kBadChecksumPeriod)) transport_.send(f);
      std::this_thread::sleep_for(kFramePeriod);
    }
  }

 private:
  can::UdpTransport transport_;
};

TEST(VehicleCanAdapterNode, PublishesUdpFramesDropsABadChecksumGoesStaleAndRecovers) {
  auto node_context = test::loopback_context(kUdpDomain, "adapter");
  auto probe_context = test::loopback_context(kUdpDomain, "probe");
  Collector<VehicleState> states(probe_context, "vehicle/state", core::qos::kSensor.with_depth(1000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  const std::uint16_t port = free_udp_port();
  auto node = make_adapter(node_context, "vca_udp", {param("transport", "udp"), param("udp.port", std::int64_t{port})});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(states.wait_matched()) << "vehicle/state not discovered within 10 s";
  ASSERT_TRUE(node_reaches_probe(diagnostics, "vca_udp")) << "no diagnostics from the configured node";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());

  ComsEcu ecu;
  UdpSender sender(port);
  sender.send(ecu, 0, kPeriods);
  const std::vector<int> periods = good_periods();
  ASSERT_TRUE(eventually([&] { return valid_samples(states).size() >= periods.size(); }))
      << "only " << valid_samples(states).size() << " of " << periods.size() << " vehicle/state samples within 5 s";
  expect_samples_match_periods(valid_samples(states), periods);
  EXPECT_TRUE(diagnostics.wait_for([&](const auto& a) { return has_node_status(a, "vca_udp", "checksum_errors", "1"); }))
      << "no diagnostic with checksum_errors = 1 within 5 s";

  // Silence: the state goes invalid, with an ERROR diagnostic.
  const auto stale = states.wait_for([](const VehicleState& s) { return !s.valid(); });
  ASSERT_TRUE(stale) << "no vehicle/state with valid = false within 5 s of silence";
  EXPECT_GE(stale->age_ms(), static_cast<std::uint32_t>(kStaleTimeoutS * 1000));
  EXPECT_NEAR(stale->speed_kmh(), expected(kPeriods - 1).speed_kmh, 1e-9) << "the last known speed";
  std::cout << "first invalid vehicle/state: age_ms = " << stale->age_ms() << " (stale timeout "
            << kStaleTimeoutS * 1000 << " ms, watchdog 20 ms)\n";
  EXPECT_TRUE(diagnostics.wait_for([&](const auto& a) {
    return has_node_level(a, "vca_udp", diagnostic_msgs::msg::DiagnosticStatus_Constants::ERROR);
  })) << "no ERROR diagnostic while stale";

  // Frames resume: valid again by itself.
  states.clear();
  sender.send(ecu, kPeriods, kPeriods + 3);
  const auto back = states.wait_for([](const VehicleState& s) { return s.valid(); });
  ASSERT_TRUE(back) << "no valid vehicle/state within 5 s after frames resumed";
  EXPECT_NEAR(back->speed_kmh(), expected(kPeriods).speed_kmh, 1e-9);
  EXPECT_TRUE(diagnostics.wait_for([&](const auto& a) { return has_node_status(a, "vca_udp", "stale_events", "1"); }));
  EXPECT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  EXPECT_TRUE(node->trigger(core::Transition::InactiveShutdown).succeeded());
}

/// Sends cannelloni datagrams with sequence numbers of the test's choosing (a gap = datagrams
/// the network lost), and raw bytes (a malformed datagram).
class RawCannelloniSender {
 public:
  explicit RawCannelloniSender(std::uint16_t port) : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~RawCannelloniSender() { ::close(fd_); }
  RawCannelloniSender(const RawCannelloniSender&) = delete;
  RawCannelloniSender& operator=(const RawCannelloniSender&) = delete;
  void send(const can::CanFrame& frame, std::uint8_t sequence) {
    bytes(can::encode_cannelloni(std::span<const can::CanFrame>(&frame, 1), sequence));
  }
  void bytes(const std::vector<std::uint8_t>& datagram) {
    ASSERT_EQ(::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_),
              static_cast<ssize_t>(datagram.size()));
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

TEST(VehicleCanAdapterNode, TellsDatagramsTheNetworkLostFromFaultsOnTheBus) {
  auto node_context = test::loopback_context(kTransportLossDomain, "adapter");
  auto probe_context = test::loopback_context(kTransportLossDomain, "probe");
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  const std::uint16_t port = free_udp_port();
  auto node = make_adapter(node_context, "vca_loss", {param("transport", "udp"), param("udp.port", std::int64_t{port})});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node_reaches_probe(diagnostics, "vca_loss")) << "no diagnostics from the configured node";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());

  // One frame per datagram, as plant_sim sends them. Periods 4 and 5 never arrive: their 6
  // datagrams are "lost on the network" (a sequence gap of 6), and every message's counter jumps
  // by 2 periods. A malformed datagram is rejected by the transport and does not advance it.
  ComsEcu ecu;
  RawCannelloniSender sender(port);
  std::uint8_t sequence = 0;
  for (int k = 0; k < 10; ++k) {
    for (const auto& f : ecu.period(k, 0ns)) {
      if (k != 4 && k != 5) sender.send(f, sequence);
      ++sequence;
    }
    if (k == 7) sender.bytes({0x02, 0x01});  // a truncated cannelloni header
    std::this_thread::sleep_for(kFramePeriod);
  }
  const auto counted = diagnostics.wait_for([](const DiagnosticArray& a) {
    return has_node_status(a, "vca_loss", "frames_received", "24");
  });
  ASSERT_TRUE(counted) << "no diagnostic with 24 frames received within 5 s";
  for (const auto& s : counted->status()) {
    if (s.name() != "vca_loss") continue;
    EXPECT_EQ(test::diagnostic_value(s, "transport_datagrams_lost"), "6");
    EXPECT_EQ(test::diagnostic_value(s, "transport_malformed"), "1");
    EXPECT_EQ(test::diagnostic_value(s, "transport_out_of_order"), "0");
    EXPECT_EQ(test::diagnostic_value(s, "counter_jumps"), "3") << "one per message";
    EXPECT_EQ(test::diagnostic_value(s, "frames_lost"), "6");
    EXPECT_EQ(test::diagnostic_value(s, "checksum_errors"), "0");
  }
  EXPECT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
}

TEST(VehicleCanAdapterNode, LogReplayGivesTheSameSamplesAndTheFilteredAcceleration) {
  const auto log_path = (std::filesystem::temp_directory_path() / "vca_integration_replay.log").string();
  {
    ComsEcu ecu;
    can::CandumpWriter writer(log_path);
    const std::chrono::nanoseconds t0 = 1700000000s;
    for (int k = 0; k < kPeriods; ++k) {
      for (const auto& f : ecu.period(k, t0 + k * kFramePeriod, k == kBadChecksumPeriod)) writer.write(f, "can0");
    }
  }
  auto node_context = test::loopback_context(kLogDomain, "adapter");
  auto probe_context = test::loopback_context(kLogDomain, "probe");
  Collector<VehicleState> states(probe_context, "vehicle/state", core::qos::kSensor.with_depth(1000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  auto node = make_adapter(node_context, "vca_log",
                           {param("transport", "log"), param("log.file", log_path), param("log.rate", 1.0)});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(states.wait_matched()) << "vehicle/state not discovered within 10 s";
  ASSERT_TRUE(node_reaches_probe(diagnostics, "vca_log")) << "no diagnostics from the configured node";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());

  const std::vector<int> periods = good_periods();
  // The replay runs in real time; on a loaded machine it and the delivery can take well over
  // its nominal length, so the bound is generous (it only keeps a broken build from hanging).
  ASSERT_TRUE(eventually([&] { return valid_samples(states).size() >= periods.size(); }, 30s))
      << "only " << valid_samples(states).size() << " of " << periods.size() << " samples from the log within 30 s";
  const auto samples = valid_samples(states);
  expect_samples_match_periods(samples, periods);

  // The log's own times drive the derivative: a 5 m/s² ramp through a first-order low-pass,
  // alpha = dt / (tau + dt) per step (the dropped frame makes one 40 ms step).
  double accel = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i > 0) {
      const double dt = (periods[i] - periods[i - 1]) * 0.02;
      accel += dt / (kFilterTauS + dt) * (kRampAccelMps2 - accel);
    }
    EXPECT_NEAR(samples[i].accel_mps2(), accel, 1e-6) << "sample " << i;
  }
  EXPECT_TRUE(diagnostics.wait_for([&](const auto& a) { return has_node_status(a, "vca_log", "checksum_errors", "1"); }));
  // The end of the log is silence like any other.
  EXPECT_TRUE(states.wait_for([](const VehicleState& s) { return !s.valid(); })) << "no stale state after the log ended";
  EXPECT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  std::filesystem::remove(log_path);
}

TEST(VehicleCanAdapterNode, WalksTheLifecycleAndPublishesOnlyWhileActive) {
  auto node_context = test::loopback_context(kLifecycleDomain, "adapter");
  auto probe_context = test::loopback_context(kLifecycleDomain, "probe");
  Collector<VehicleState> states(probe_context, "vehicle/state", core::qos::kSensor.with_depth(1000));
  const std::uint16_t port = free_udp_port();
  auto node = make_adapter(node_context, "vca_lifecycle", {param("udp.port", std::int64_t{port})});
  EXPECT_EQ(node->state(), core::State::Unconfigured);

  ComsEcu ecu;
  UdpSender sender(port);
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
    EXPECT_EQ(node->state(), core::State::Inactive);
    ASSERT_TRUE(states.wait_matched());
    ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
    EXPECT_EQ(node->state(), core::State::Active);
    sender.send(ecu, 0, 3);
    EXPECT_TRUE(states.wait_for([](const VehicleState& s) { return s.valid(); })) << "nothing published while active";

    ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
    EXPECT_EQ(node->state(), core::State::Inactive);
    states.clear();
    sender.send(ecu, 3, 3 + 15);  // 300 ms of frames (to a closed port) and well past the stale timeout
    std::this_thread::sleep_for(std::chrono::duration<double>(kStaleTimeoutS));
    EXPECT_EQ(states.size(), 0u) << "published while inactive";

    ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
    EXPECT_EQ(node->state(), core::State::Unconfigured);
  }
  EXPECT_TRUE(node->trigger(core::Transition::UnconfiguredShutdown).succeeded());
  EXPECT_EQ(node->state(), core::State::Finalized);
}

TEST(VehicleCanAdapterNode, RejectsBadParametersWithClearReasons) {
  auto context = test::loopback_context(kParameterDomain, "adapter");
  can::UdpTransport squatter({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
  const std::int64_t taken_port = squatter.local_port();
  auto node = make_adapter(context, "vca_params", {param("udp.port", taken_port)});
  const std::vector<core::Parameter> good = {{"transport", "udp"},
                                             {"speed_signal", "WHEEL_SPEED"},
                                             {"dbc_file", config("coms.dbc")}};
  // One bad setting at a time, on top of good ones: configure fails naming it and the node
  // stays unconfigured.
  const auto configure_reason = [&](core::Parameter bad) {
    EXPECT_TRUE(node->parameters().set(good).successful);
    const core::SetResult set = node->parameters().set({bad});
    EXPECT_TRUE(set.successful) << set.reason;
    const core::TransitionResult r = node->trigger(core::Transition::Configure);
    EXPECT_FALSE(r.succeeded());
    EXPECT_EQ(node->state(), core::State::Unconfigured);
    return r.reason;
  };
  EXPECT_EQ(configure_reason({"transport", "can"}), "transport = 'can': must be one of udp, socketcan, log");
  EXPECT_NE(configure_reason({"speed_signal", "SPEED"}).find("speed_signal = 'SPEED': no message in"),
            std::string::npos);
  EXPECT_NE(configure_reason({"dbc_file", "/nonexistent/coms.dbc"}).find("/nonexistent/coms.dbc"), std::string::npos);
  EXPECT_NE(configure_reason({"transport", "log"}).find("log.file"), std::string::npos);

  // Out-of-range values are refused when set or declared, naming the parameter.
  const core::SetResult negative = node->parameters().set({{"stale_timeout_s", -1.0}});
  EXPECT_FALSE(negative.successful);
  EXPECT_NE(negative.reason.find("stale_timeout_s"), std::string::npos) << negative.reason;
  try {
    make_adapter(context, "vca_params_declared", {param("stale_timeout_s", -1.0)});
    ADD_FAILURE() << "a negative stale timeout was accepted";
  } catch (const core::ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("stale_timeout_s"), std::string::npos) << e.what();
  }

  // A port already taken fails activate, naming it, and leaves the node inactive.
  ASSERT_TRUE(node->parameters().set(good).successful);
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  const core::TransitionResult r = node->trigger(core::Transition::Activate);
  EXPECT_FALSE(r.succeeded());
  EXPECT_NE(r.reason.find(std::to_string(taken_port)), std::string::npos) << r.reason;
  EXPECT_EQ(node->state(), core::State::Inactive);
}

TEST(VehicleCanAdapterNode, ConfiguresFromTheShippedParameterFile) {
  auto context = test::loopback_context(kShippedFileDomain, "adapter");
  std::vector<core::ParameterOverride> params =
      core::load_parameter_file(config("vehicle_can_adapter.yaml"), "vehicle_can_adapter");
  // Its paths are relative to the project root; the test runs elsewhere.
  params.push_back(param("dbc_file", config("coms.dbc")));
  params.push_back(param("checks_file", config("coms_checks.yaml")));
  auto node = core::make_node<VehicleCanAdapterNode>(context, core::NodeOptions{"vehicle_can_adapter", params});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter of the node";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
}

}  // namespace
}  // namespace ddc::vehicle_can_adapter
