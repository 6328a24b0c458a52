// plant_sim over loopback DDS and UDP: its lifecycle, its parameter checks, the COMS frames as
// vehicle_can_adapter decodes them, `clock` and muscle_state in sim time, muscle commands that
// press the pedal, the pedal e-stop, falling behind, and the shipped parameter file.
// Every run uses a high real_time_factor, and every assertion is on sim time, counts and values.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "adapter_test_util.hpp"
#include "ddc/can/candump.hpp"
#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/plant_sim/plant_sim_node.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"
#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

namespace ddc::plant_sim {
namespace {

using namespace std::chrono_literals;
using test::Collector;
using test::eventually;
using Clock = rosgraph_msgs::msg::Clock;
using MuscleState = ddc_msgs::msg::MuscleState;
using MuscleCommand = ddc_msgs::msg::MuscleCommand;
using DiagnosticArray = diagnostic_msgs::msg::DiagnosticArray;
using DiagnosticStatus = diagnostic_msgs::msg::DiagnosticStatus;

// Domains 80–88 and 20 are this file's.
constexpr int kLifecycleDomain = 80;
constexpr int kParameterDomain = 81;
constexpr int kFramesDomain = 82;
constexpr int kLogDomain = 83;
constexpr int kPressDomain = 84;
constexpr int kRejectDomain = 85;
constexpr int kBehindDomain = 86;
constexpr int kShippedFileDomain = 87;
constexpr int kAdapterDomain = 88;
constexpr int kResetDomain = 20;

constexpr double kFactor = 20.0;          // sim s per wall s in these tests
constexpr double kClockRateHz = 100.0;    // 2000 clock samples per wall second at kFactor
constexpr double kStatePeriodS = 0.005;   // muscle_state at its default 200 Hz
constexpr double kCanPeriodS = 0.02;      // plant.yaml sim.can_rate_hz = 50
constexpr auto kLongWait = 20s;           // bound only; a loaded machine runs the sim slower

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

using ddc::test::param;

double seconds(const builtin_interfaces::msg::Time& t) { return static_cast<double>(core::from_time_msg(t)) * 1e-9; }

/// A multiple of @p period within 1 ns.
bool on_grid(double t_s, double period_s) {
  const double k = std::round(t_s / period_s);
  return std::abs(t_s - k * period_s) < 1e-9;
}

std::shared_ptr<PlantSimNode> make_sim(std::shared_ptr<core::Context> context, const std::string& name,
                                       std::vector<core::ParameterOverride> extra) {
  std::vector<core::ParameterOverride> params = {
      param("plant_file", config("plant.yaml")),        param("dbc_file", config("coms.dbc")),
      param("checks_file", config("coms_checks.yaml")), param("real_time_factor", kFactor),
      param("clock_rate_hz", kClockRateHz)};
  params.insert(params.end(), extra.begin(), extra.end());
  return core::make_node<PlantSimNode>(std::move(context), core::NodeOptions{name, params});
}

/// The newest diagnostic status of @p node that satisfies @p match.
std::optional<DiagnosticStatus> find_status(Collector<DiagnosticArray>& diagnostics, const std::string& node,
                                            const std::function<bool(const DiagnosticStatus&)>& match,
                                            std::chrono::milliseconds timeout = test::kSampleTimeout) {
  std::optional<DiagnosticStatus> found;
  diagnostics.wait_for(
      [&](const DiagnosticArray& a) {
        for (const auto& s : a.status()) {
          if (s.name() == node && match(s)) found = s;
        }
        return found.has_value();
      },
      timeout);
  return found;
}

double value_of(const DiagnosticStatus& s, const std::string& key) { return std::stod(test::diagnostic_value(s, key)); }

/// The "inactive at sim time …" status deactivate publishes, with the final counters.
std::optional<DiagnosticStatus> final_status(Collector<DiagnosticArray>& diagnostics, const std::string& node) {
  return find_status(diagnostics, node, [](const DiagnosticStatus& s) {
    return s.message().rfind("inactive at sim time", 0) == 0;
  });
}

/// One decoded CAN cycle as vehicle_can_adapter would publish it, with its sim time (the n-th
/// speed frame of a run from t = 0 is at n × 20 ms: the plant sends exactly at its CAN rate).
struct Cycle {
  double sim_time_s = 0;
  double speed_kmh = 0;
  double accel_pedal = 0;
  double motor_torque_nm = 0;
};

/// Receives the COMS frames on a UDP port and decodes them with the adapter's own tracker.
class ComsReceiver {
 public:
  ComsReceiver()
      : transport_({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0}),
        tracker_(can::DbcCodec(can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml"))),
                 vehicle_can_adapter::TrackerOptions{}) {
    tracker_.start(0ns);
    thread_ = std::thread([this] { run(); });
  }
  ~ComsReceiver() {
    stop_ = true;
    thread_.join();
  }
  std::uint16_t port() const { return transport_.local_port(); }
  std::vector<Cycle> cycles() {
    std::lock_guard lock(mutex_);
    return cycles_;
  }
  /// The newest cycle (all zero before the first).
  Cycle last() {
    std::lock_guard lock(mutex_);
    return cycles_.empty() ? Cycle{} : cycles_.back();
  }
  std::size_t frames() {
    std::lock_guard lock(mutex_);
    return tracker_.counters().received;
  }
  vehicle_can_adapter::FrameCounters counters() {
    std::lock_guard lock(mutex_);
    return tracker_.counters();
  }

 private:
  void run() {
    while (!stop_) {
      const can::ReceiveResult r = transport_.receive(20ms);
      if (!r.ok()) continue;
      std::lock_guard lock(mutex_);
      if (auto s = tracker_.on_frame(r.frame, r.frame.timestamp)) {
        cycles_.push_back({static_cast<double>(tracker_.counters().speed_frames) * kCanPeriodS, s->speed_kmh,
                           s->accel_pedal, s->motor_torque_nm});
      }
    }
  }

  can::UdpTransport transport_;
  std::mutex mutex_;
  vehicle_can_adapter::VehicleStateTracker tracker_;
  std::vector<Cycle> cycles_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void expect_clean_decode(const vehicle_can_adapter::FrameCounters& c) {
  EXPECT_EQ(c.checksum_errors, 0u);
  EXPECT_EQ(c.counter_errors, 0u);
  EXPECT_EQ(c.counter_jumps, 0u) << c.frames_lost << " frames lost";
  EXPECT_EQ(c.length_errors, 0u);
  EXPECT_EQ(c.ignored, 0u);
}

std::vector<double> clock_times(Collector<Clock>& clock) {
  std::vector<double> out;
  for (const auto& c : clock.samples()) out.push_back(seconds(c.clock()));
  return out;
}

double latest_clock(Collector<Clock>& clock) {
  const auto t = clock_times(clock);
  return t.empty() ? -1.0 : t.back();
}

TEST(PlantSimNode, WalksTheLifecycleKeepsItsStateAcrossDeactivateAndPublishesOnlyWhileActive) {
  auto node_context = test::loopback_context(kLifecycleDomain, "sim");
  auto probe_context = test::loopback_context(kLifecycleDomain, "probe");
  Collector<Clock> clock(probe_context, "clock", core::qos::kClock.with_depth(10000));
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor.with_depth(10000));
  ComsReceiver can_rx;
  auto node = make_sim(node_context, "sim_lifecycle", {param("udp.remote_port", std::int64_t{can_rx.port()})});
  EXPECT_EQ(node->state(), core::State::Unconfigured);

  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  EXPECT_EQ(node->state(), core::State::Inactive);
  ASSERT_TRUE(clock.wait_matched()) << "clock not discovered within 10 s";
  ASSERT_TRUE(states.wait_matched()) << "muscle_state not discovered within 10 s";
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(clock.size(), 0u) << "clock published while inactive";
  EXPECT_EQ(states.size(), 0u) << "muscle_state published while inactive";
  EXPECT_EQ(can_rx.frames(), 0u) << "CAN frames sent while inactive";

  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  EXPECT_EQ(node->state(), core::State::Active);
  ASSERT_TRUE(eventually([&] { return latest_clock(clock) >= 1.0; }, kLongWait)) << "clock did not reach 1 s of sim time";
  EXPECT_TRUE(eventually([&] { return can_rx.frames() > 0 && states.size() > 0; }));

  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  EXPECT_EQ(node->state(), core::State::Inactive);
  std::this_thread::sleep_for(200ms);  // samples already in flight
  const std::size_t clock_count = clock.size(), state_count = states.size(), frame_count = can_rx.frames();
  const double paused_at = latest_clock(clock);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(clock.size(), clock_count) << "clock published after deactivate";
  EXPECT_EQ(states.size(), state_count) << "muscle_state published after deactivate";
  EXPECT_EQ(can_rx.frames(), frame_count) << "CAN frames sent after deactivate";

  // Activated again: the simulation continues where it stopped.
  clock.clear();
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(eventually([&] { return latest_clock(clock) >= paused_at + 0.5; }, kLongWait));
  const auto resumed = clock_times(clock);
  EXPECT_GT(resumed.front(), paused_at) << "sim time went back after deactivate/activate";
  // The pause lasted 0.5 s of wall time, 10 s of sim time at kFactor had it been owed.
  EXPECT_LE(resumed.front(), paused_at + 1.0) << "sim time jumped over the pause";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());

  // Cleanup resets the simulation: the next run starts at t = 0 again.
  ASSERT_TRUE(node->trigger(core::Transition::Cleanup).succeeded());
  EXPECT_EQ(node->state(), core::State::Unconfigured);
  std::this_thread::sleep_for(200ms);
  clock.clear();
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(eventually([&] { return clock.size() >= 10; }, kLongWait));
  EXPECT_LT(clock_times(clock).front(), 0.5) << "a new configuration did not restart at sim time 0";
  ASSERT_TRUE(node->trigger(core::Transition::ActiveShutdown).succeeded());
  EXPECT_EQ(node->state(), core::State::Finalized);
}

TEST(PlantSimNode, RejectsBadSettingsNamingThem) {
  auto context = test::loopback_context(kParameterDomain, "sim");
  const std::string broken = (std::filesystem::temp_directory_path() / "plant_sim_broken_plant.yaml").string();
  {
    std::ofstream out(broken);
    out << "sim:\n  dt: [0.001\n";  // malformed YAML
  }
  auto node = make_sim(context, "sim_params", {});
  const std::vector<core::Parameter> good = {{"plant_file", config("plant.yaml")},
                                             {"plant_set", std::vector<std::string>{}},
                                             {"clock_rate_hz", kClockRateHz},
                                             {"transport", "udp"},
                                             {"speed_signal", "WHEEL_SPEED"},
                                             {"dbc_file", config("coms.dbc")}};
  // One bad setting at a time on top of good ones: configure fails naming it, the node stays
  // unconfigured.
  const auto configure_reason = [&](core::Parameter bad) {
    EXPECT_TRUE(node->parameters().set(good).successful);
    const core::SetResult set = node->parameters().set({bad});
    EXPECT_TRUE(set.successful) << set.reason;
    const core::TransitionResult r = node->trigger(core::Transition::Configure);
    EXPECT_FALSE(r.succeeded()) << bad.name;
    EXPECT_EQ(node->state(), core::State::Unconfigured);
    return r.reason;
  };
  const auto contains = [](const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  };
  std::string r = configure_reason({"plant_file", "/nonexistent/plant.yaml"});
  EXPECT_TRUE(contains(r, "/nonexistent/plant.yaml")) << r;
  r = configure_reason({"plant_file", broken});
  EXPECT_TRUE(contains(r, broken)) << r;
  r = configure_reason({"plant_set", std::vector<std::string>{"coms.inertia=-1"}});
  EXPECT_TRUE(contains(r, "plant_set[0] = 'coms.inertia=-1'") && contains(r, "coms.inertia")) << r;
  r = configure_reason({"plant_set", std::vector<std::string>{"coms.delay=0.6", "no_equals_sign"}});
  EXPECT_TRUE(contains(r, "plant_set[1] = 'no_equals_sign': must be key=value")) << r;
  r = configure_reason({"clock_rate_hz", 300.0});
  EXPECT_TRUE(contains(r, "clock_rate_hz = 300") && contains(r, "not a whole number of plant steps")) << r;
  r = configure_reason({"transport", "can"});
  EXPECT_EQ(r, "transport = 'can': must be one of udp, socketcan, log");
  r = configure_reason({"speed_signal", "SPEED"});
  EXPECT_TRUE(contains(r, "speed_signal = 'SPEED': no message in")) << r;
  r = configure_reason({"dbc_file", "/nonexistent/coms.dbc"});
  EXPECT_TRUE(contains(r, "/nonexistent/coms.dbc")) << r;

  // Out-of-range values are refused when set or declared, naming the parameter.
  const core::SetResult zero = node->parameters().set({{"real_time_factor", 0.0}});
  EXPECT_FALSE(zero.successful);
  EXPECT_TRUE(contains(zero.reason, "real_time_factor")) << zero.reason;
  try {
    make_sim(context, "sim_params_declared", {param("clock_rate_hz", 5000.0)});
    ADD_FAILURE() << "clock_rate_hz = 5000 was accepted";
  } catch (const core::ParameterError& e) {
    EXPECT_TRUE(contains(e.what(), "clock_rate_hz")) << e.what();
  }

  // SocketCAN on an interface this machine does not have: activate fails naming it.
  ASSERT_TRUE(node->parameters().set(good).successful);
  ASSERT_TRUE(node->parameters().set({{"transport", "socketcan"}, {"interface", "vcan_plantsim7"}}).successful);
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  const core::TransitionResult activate = node->trigger(core::Transition::Activate);
  EXPECT_FALSE(activate.succeeded());
  EXPECT_TRUE(contains(activate.reason, "vcan_plantsim7")) << activate.reason;
  EXPECT_EQ(node->state(), core::State::Inactive);
  std::filesystem::remove(broken);
}

TEST(PlantSimNode, SendsCheckedComsFramesAtTheCanRateWithClockAndMuscleStateInSimTime) {
  auto node_context = test::loopback_context(kFramesDomain, "sim");
  auto probe_context = test::loopback_context(kFramesDomain, "probe");
  Collector<Clock> clock(probe_context, "clock", core::qos::kClock.with_depth(10000));
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor.with_depth(10000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  ComsReceiver can_rx;
  auto node = make_sim(node_context, "sim_frames", {param("udp.remote_port", std::int64_t{can_rx.port()})});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(clock.wait_matched() && states.wait_matched()) << "clock/muscle_state not discovered within 10 s";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(eventually([&] { return latest_clock(clock) >= 2.0; }, kLongWait)) << "clock did not reach 2 s of sim time";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());

  const auto final = final_status(diagnostics, "sim_frames");
  ASSERT_TRUE(final) << "no diagnostic after deactivate";
  const double sim_time_s = value_of(*final, "sim_time_s");
  const auto frames_sent = static_cast<std::size_t>(value_of(*final, "frames_sent"));
  const auto speed_frames = static_cast<std::size_t>(std::floor(sim_time_s / kCanPeriodS + 1e-9));
  EXPECT_GE(sim_time_s, 2.0);
  EXPECT_EQ(frames_sent, 3 * speed_frames) << "one pedal, torque and speed frame per 20 ms of sim time";
  ASSERT_TRUE(eventually([&] { return can_rx.frames() >= frames_sent; })) << can_rx.frames() << " of " << frames_sent;
  const auto counters = can_rx.counters();
  EXPECT_EQ(counters.received, frames_sent);
  EXPECT_EQ(counters.speed_frames, speed_frames) << "speed frames at 50 Hz of sim time";
  expect_clean_decode(counters);
  EXPECT_EQ(test::diagnostic_value(*final, "send_errors"), "0");

  // clock: from sim time 0, on the 10 ms grid, increasing, up to the final time.
  const auto times = clock_times(clock);
  ASSERT_FALSE(times.empty());
  EXPECT_LE(times.front(), 0.1) << "the clock starts at sim time 0";
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_TRUE(on_grid(times[i], 1.0 / kClockRateHz)) << times[i];
    if (i > 0) {
      EXPECT_GT(times[i], times[i - 1]);
    }
  }
  EXPECT_LE(times.back(), sim_time_s + 1e-9);
  std::cout << "clock: " << times.size() << " samples received of " << test::diagnostic_value(*final, "clock_samples")
            << " published over " << sim_time_s << " s of sim time\n";

  // muscle_state: the three muscles, on the 5 ms grid, with the winch lengths and tensions.
  const auto samples = states.samples();
  ASSERT_FALSE(samples.empty());
  for (const MuscleState& m : samples) {
    ASSERT_EQ(m.names(), (std::vector<std::string>{"tibialis_anterior", "soleus", "gastrocnemius"}));
    ASSERT_EQ(m.length_m().size(), 3u);
    ASSERT_EQ(m.tension_n().size(), 3u);
    ASSERT_EQ(m.temperature_c().size(), 3u);
    EXPECT_TRUE(on_grid(seconds(m.stamp()), kStatePeriodS)) << seconds(m.stamp());
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_GT(m.length_m()[k], 0.3);
      EXPECT_GT(m.tension_n()[k], 50.0) << "pretensioned wires pull";
    }
  }
  // At rest on the pedal the encoder reads the contact angle (plant.yaml pedal.contact_deg = 12).
  EXPECT_NEAR(samples.back().joint_encoder_deg(), 12.0, 0.5);
}

TEST(PlantSimNode, LogTransportWritesEveryCycleStampedWithSimTime) {
  const std::string log_path = (std::filesystem::temp_directory_path() / "plant_sim_integration.log").string();
  auto node_context = test::loopback_context(kLogDomain, "sim");
  auto probe_context = test::loopback_context(kLogDomain, "probe");
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  auto node = make_sim(node_context, "sim_log",
                       {param("transport", "log"), param("log.file", log_path), param("start_time_s", 100.0)});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(find_status(diagnostics, "sim_log", [](const auto& s) {
                const std::string t = test::diagnostic_value(s, "sim_time_s");
                return !t.empty() && std::stod(t) >= 101.0;
              }, kLongWait))
      << "the sim did not reach 1 s";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  const auto final = final_status(diagnostics, "sim_log");
  ASSERT_TRUE(final);
  const double sim_time_s = value_of(*final, "sim_time_s");

  can::DbcCodec rx(can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml")));
  can::CandumpReader reader(log_path);
  std::size_t speed_frames = 0, records = 0;
  while (auto record = reader.next()) {
    ++records;
    const can::DecodedFrame d = rx.decode(record->frame);
    ASSERT_EQ(d.status, can::DecodeStatus::kOk) << "line " << reader.line_number() << ": " << can::to_string(d.status);
    if (d.message->name != "COMS_WHEEL_SPEED") continue;
    ++speed_frames;
    // Speed frame n of a run that starts at sim time 100 s is at 100 s + n × 20 ms exactly.
    EXPECT_EQ(record->frame.timestamp, 100s + static_cast<std::int64_t>(speed_frames) * 20ms) << "line " << reader.line_number();
  }
  EXPECT_EQ(speed_frames, static_cast<std::size_t>(std::floor((sim_time_s - 100.0) / kCanPeriodS + 1e-6)));
  EXPECT_EQ(records, 3 * speed_frames);
  std::filesystem::remove(log_path);
}

/// Configures and activates @p node once the probe's muscle_state reader and muscle_command
/// writer are matched; returns the first muscle_state (the plant at rest), or nullopt after
/// reporting what failed.
std::optional<MuscleState> bring_up(PlantSimNode& node, Collector<MuscleState>& states,
                                    core::Publisher<MuscleCommand>& commands) {
  if (!node.trigger(core::Transition::Configure).succeeded()) {
    ADD_FAILURE() << "configure failed";
    return std::nullopt;
  }
  if (!states.wait_matched()) {
    ADD_FAILURE() << "muscle_state not discovered within 10 s";
    return std::nullopt;
  }
  if (!eventually([&] { return commands.matched_subscriptions() > 0; }, test::kDiscoveryTimeout)) {
    ADD_FAILURE() << "muscle_command subscription not discovered within 10 s";
    return std::nullopt;
  }
  if (!node.trigger(core::Transition::Activate).succeeded()) {
    ADD_FAILURE() << "activate failed";
    return std::nullopt;
  }
  auto first = states.wait_for([](const MuscleState&) { return true; });
  if (!first) ADD_FAILURE() << "no muscle_state within 5 s";
  return first;
}

/// Plantar flexion from @p rest: soleus and gastrocnemius wound 15 mm shorter, tibialis anterior
/// paid out 12 mm (about 18° of ankle at their ~4.5 cm moment arms). Names in another order than
/// the plant's: they are matched by name.
MuscleCommand press_from(const MuscleState& rest) {
  MuscleCommand press;
  press.names({"gastrocnemius", "tibialis_anterior", "soleus"});
  press.length_m({rest.length_m()[2] - 0.015, rest.length_m()[0] + 0.012, rest.length_m()[1] - 0.015});
  press.max_tension_n({700.0, 700.0, 700.0});
  return press;
}

TEST(PlantSimNode, PressingCommandRaisesTheAnkleAndTheSpeedAndTheEstopReleasesThePedal) {
  auto node_context = test::loopback_context(kPressDomain, "sim");
  auto probe_context = test::loopback_context(kPressDomain, "probe");
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor.with_depth(10000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  core::Publisher<MuscleCommand> commands(probe_context, core::dds_topic_name("musashi/muscle_command"), core::qos::kCommand);
  ComsReceiver can_rx;
  auto node = make_sim(node_context, "sim_press", {param("udp.remote_port", std::int64_t{can_rx.port()})});
  const auto first = bring_up(*node, states, commands);
  ASSERT_TRUE(first);
  const double rest_deg = first->joint_encoder_deg();
  ASSERT_TRUE(commands.publish(press_from(*first)));

  const auto pressed = states.wait_for([&](const MuscleState& m) { return m.joint_encoder_deg() > rest_deg + 5.0; },
                                       kLongWait);
  ASSERT_TRUE(pressed) << "the ankle did not plantar-flex by 5°";
  std::cout << "ankle " << rest_deg << "° → > " << rest_deg + 5.0 << "° at sim time " << seconds(pressed->stamp()) << " s\n";
  const auto moving = [&] {
    for (const Cycle& c : can_rx.cycles()) {
      if (c.speed_kmh > 0) return true;
    }
    return false;
  };
  ASSERT_TRUE(eventually(moving, kLongWait)) << "the decoded wheel speed never rose above 0";
  ASSERT_TRUE(eventually([&] { return can_rx.last().speed_kmh > 2.0; }, kLongWait)) << "the car is not speeding up";
  const double estop_at_s = can_rx.last().sim_time_s;

  // E-stop: the pedal is released, the accelerator reads 0, and the car stops accelerating.
  ASSERT_TRUE(node->parameters().set({{"pedal_estop", true}}).successful);
  ASSERT_TRUE(eventually([&] { return can_rx.last().sim_time_s > estop_at_s + 5.0; }, kLongWait)) << "the sim did not run 5 s past the e-stop";
  const auto cycles = can_rx.cycles();
  std::optional<double> released_at;
  for (const Cycle& c : cycles) {
    if (c.sim_time_s > estop_at_s && c.accel_pedal == 0.0 && !released_at) released_at = c.sim_time_s;
  }
  ASSERT_TRUE(released_at) << "the accelerator never read 0 after the e-stop";
  EXPECT_LE(*released_at - estop_at_s, 2.0) << "the pedal took more than 2 s of sim time to release";
  // The motor's 0.5 s delay and 0.15 s lag hold the torque a little longer; from 1.5 s after the
  // release the speed only falls (rolling friction and regeneration).
  double at_settle = -1, peak_after = 0, last = 0;
  for (const Cycle& c : cycles) {
    if (c.sim_time_s < *released_at + 1.5) continue;
    if (at_settle < 0) at_settle = c.speed_kmh;
    peak_after = std::max(peak_after, c.speed_kmh);
    last = c.speed_kmh;
    EXPECT_EQ(c.accel_pedal, 0.0) << "at sim time " << c.sim_time_s;
  }
  ASSERT_GE(at_settle, 0.0);
  EXPECT_LE(peak_after, at_settle + 0.1) << "speed rose after the pedal was released";
  EXPECT_LT(last, at_settle - 0.5) << "the car did not slow down";
  expect_clean_decode(can_rx.counters());
  const auto released = find_status(diagnostics, "sim_press",
                                    [](const auto& s) { return test::diagnostic_value(s, "pedal_released") == "true"; });
  ASSERT_TRUE(released) << "no diagnostic with pedal_released = true";
  EXPECT_EQ(test::diagnostic_value(*released, "commands_applied"), "1");
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
}

TEST(PlantSimNode, ResetGivesAFreshPlantAtRestWhileTheClockGoesOn) {
  using TriggerRequest = ddc_srvs::srv::Trigger_Request;
  using TriggerResponse = ddc_srvs::srv::Trigger_Response;
  auto node_context = test::loopback_context(kResetDomain, "sim");
  auto probe_context = test::loopback_context(kResetDomain, "probe");
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor.with_depth(10000));
  Collector<Clock> clock(probe_context, "clock", core::qos::kClock.with_depth(100000));
  core::Publisher<MuscleCommand> commands(probe_context, core::dds_topic_name("musashi/muscle_command"), core::qos::kCommand);
  core::Client<TriggerRequest, TriggerResponse> reset(probe_context, "sim_reset/reset");
  ComsReceiver can_rx;
  auto node = make_sim(node_context, "sim_reset", {param("udp.remote_port", std::int64_t{can_rx.port()})});
  EXPECT_THROW(reset.call(TriggerRequest{}, 1s), core::ServiceError) << "an unconfigured plant_sim serves no reset";
  const auto first = bring_up(*node, states, commands);
  ASSERT_TRUE(first);
  const double rest_deg = first->joint_encoder_deg();

  // Press (as the pressing test does) until the car moves at more than 2 km/h.
  const MuscleCommand press = press_from(*first);
  ASSERT_TRUE(commands.publish(press));
  ASSERT_TRUE(eventually([&] { return can_rx.last().speed_kmh > 2.0; }, kLongWait)) << "the car is not speeding up";
  // Stop pressing: hold the rest lengths, so that the fresh plant is not pressed again.
  MuscleCommand hold;
  hold.names({"tibialis_anterior", "soleus", "gastrocnemius"});
  hold.length_m(first->length_m());
  hold.max_tension_n({700.0, 700.0, 700.0});
  ASSERT_TRUE(commands.publish(hold));
  const double before_s = latest_clock(clock);

  const TriggerResponse r = reset.call(TriggerRequest{}, 5s);
  ASSERT_TRUE(r.success()) << r.message();
  EXPECT_NE(r.message().find("seed 1"), std::string::npos) << r.message();
  // The reply names the sim time of the swap. The clock goes on (never back), and the first CAN
  // cycles after the reset read a car at rest.
  const std::size_t at = r.message().find("at sim time ");
  ASSERT_NE(at, std::string::npos) << r.message();
  const double reset_at_s = std::stod(r.message().substr(at + 12));
  EXPECT_GE(reset_at_s, before_s);
  ASSERT_TRUE(eventually([&] { return latest_clock(clock) > reset_at_s + 1.0; }, kLongWait)) << "the clock stopped";
  const std::vector<double> times = clock_times(clock);
  for (std::size_t i = 1; i < times.size(); ++i) ASSERT_GT(times[i], times[i - 1]) << "clock went back at sample " << i;
  std::optional<double> speed_after;
  for (const Cycle& c : can_rx.cycles()) {
    if (c.sim_time_s > reset_at_s && c.sim_time_s < reset_at_s + 0.1) speed_after = c.speed_kmh;
  }
  ASSERT_TRUE(speed_after) << "no CAN cycle in the 0.1 s after the reset";
  EXPECT_LT(*speed_after, 1.0) << "the fresh plant is still moving";
  const auto rested = states.wait_for([&](const MuscleState& m) { return seconds(m.stamp()) > reset_at_s + 0.5; }, kLongWait);
  ASSERT_TRUE(rested);
  EXPECT_NEAR(rested->joint_encoder_deg(), rest_deg, 1.0) << "the ankle is not back at its start posture";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  // Inactive: the reset is applied on the spot.
  ASSERT_TRUE(node->parameters().set({{"seed", std::int64_t{7}}}).successful);
  const TriggerResponse inactive = reset.call(TriggerRequest{}, 5s);
  EXPECT_TRUE(inactive.success()) << inactive.message();
  EXPECT_NE(inactive.message().find("seed 7"), std::string::npos) << inactive.message();
}

TEST(PlantSimNode, RejectsMalformedMuscleCommandsAndCountsThem) {
  auto node_context = test::loopback_context(kRejectDomain, "sim");
  auto probe_context = test::loopback_context(kRejectDomain, "probe");
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor.with_depth(10000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  core::Publisher<MuscleCommand> commands(probe_context, core::dds_topic_name("musashi/muscle_command"), core::qos::kCommand);
  const std::string log_path = (std::filesystem::temp_directory_path() / "plant_sim_reject.log").string();
  auto node = make_sim(node_context, "sim_reject", {param("transport", "log"), param("log.file", log_path)});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(states.wait_matched());
  ASSERT_TRUE(eventually([&] { return commands.matched_subscriptions() > 0; }, test::kDiscoveryTimeout));
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  const auto first = states.wait_for([](const MuscleState&) { return true; });
  ASSERT_TRUE(first);

  const auto send = [&](std::vector<std::string> names, std::vector<double> lengths) {
    MuscleCommand c;
    c.names(std::move(names));
    c.length_m(std::move(lengths));
    ASSERT_TRUE(commands.publish(c));
  };
  // Each would flex the ankle hard if applied.
  const double ta = first->length_m()[0] + 0.012, sol = first->length_m()[1] - 0.015, gas = first->length_m()[2] - 0.015;
  send({"tibialis_anterior", "soleus", "peroneus"}, {ta, sol, gas});
  send({"tibialis_anterior", "soleus", "gastrocnemius"}, {ta, std::nan(""), gas});
  send({"soleus", "gastrocnemius"}, {sol, gas});
  const auto counted = find_status(diagnostics, "sim_reject",
                                   [](const auto& s) { return test::diagnostic_value(s, "commands_rejected") == "3"; },
                                   kLongWait);
  ASSERT_TRUE(counted) << "no diagnostic with commands_rejected = 3";
  EXPECT_EQ(test::diagnostic_value(*counted, "commands_applied"), "0");
  EXPECT_EQ(test::diagnostic_value(*counted, "last_reject_reason"), "missing tibialis_anterior");
  // The ankle stayed where it was.
  const double t_counted = value_of(*counted, "sim_time_s");
  const auto later = states.wait_for([&](const MuscleState& m) { return seconds(m.stamp()) > t_counted + 0.5; }, kLongWait);
  ASSERT_TRUE(later);
  EXPECT_NEAR(later->joint_encoder_deg(), first->joint_encoder_deg(), 0.5) << "a rejected command moved the ankle";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  std::filesystem::remove(log_path);
}

TEST(PlantSimNode, WarnsWithTheAchievedFactorWhenItCannotKeepUp) {
  auto node_context = test::loopback_context(kBehindDomain, "sim");
  auto probe_context = test::loopback_context(kBehindDomain, "probe");
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  // Subscribers as the stack has them: every sample is serialised and sent.
  Collector<Clock> clock(probe_context, "clock", core::qos::kClock);
  Collector<MuscleState> states(probe_context, "musashi/muscle_state", core::qos::kSensor);
  // 1000 × real time with `clock` at 1 kHz and muscle_state at 200 Hz (the defaults): a million
  // clock samples per wall second is beyond this kind of machine, so it falls behind, never
  // skipping a step.
  const std::string log_path = (std::filesystem::temp_directory_path() / "plant_sim_behind.log").string();
  auto node = make_sim(node_context, "sim_behind",
                       {param("real_time_factor", 1000.0), param("clock_rate_hz", 1000.0), param("transport", "log"),
                        param("log.file", log_path)});
  ASSERT_TRUE(node->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(clock.wait_matched() && states.wait_matched()) << "clock/muscle_state not discovered within 10 s";
  ASSERT_TRUE(node->trigger(core::Transition::Activate).succeeded());
  const auto warn = find_status(diagnostics, "sim_behind", [](const DiagnosticStatus& s) {
    return s.level() == diagnostic_msgs::msg::DiagnosticStatus_Constants::WARN;
  }, kLongWait);
  ASSERT_TRUE(warn) << "no WARN diagnostic while falling behind";
  EXPECT_EQ(warn->message().rfind("falling behind: achieved real-time factor ", 0), 0u) << warn->message();
  const double achieved = value_of(*warn, "achieved_real_time_factor");
  EXPECT_GT(achieved, 0.0);
  EXPECT_LT(achieved, 1000.0);
  EXPECT_GT(value_of(*warn, "behind_s"), 0.1);
  // Steps are never skipped: sim time is exactly steps × dt.
  EXPECT_NEAR(value_of(*warn, "sim_time_s"), value_of(*warn, "steps") * 0.001, 1e-6);
  std::cout << "flat out (clock 1 kHz, muscle_state 200 Hz, both subscribed; CAN to a log): achieved real-time factor "
            << achieved << "\n";
  ASSERT_TRUE(node->trigger(core::Transition::Deactivate).succeeded());
  std::filesystem::remove(log_path);
}

TEST(PlantSimNode, ConfiguresFromTheShippedParameterFile) {
  auto context = test::loopback_context(kShippedFileDomain, "sim");
  std::vector<core::ParameterOverride> params = core::load_parameter_file(config("plant_sim.yaml"), "plant_sim");
  // Its paths are relative to the project root; the test runs elsewhere.
  params.push_back(param("plant_file", config("plant.yaml")));
  params.push_back(param("dbc_file", config("coms.dbc")));
  params.push_back(param("checks_file", config("coms_checks.yaml")));
  auto node = core::make_node<PlantSimNode>(context, core::NodeOptions{"plant_sim", params});
  EXPECT_TRUE(node->parameters().unused_overrides().empty()) << "a key of the file is not a parameter of the node";
  const core::TransitionResult r = node->trigger(core::Transition::Configure);
  EXPECT_TRUE(r.succeeded()) << r.reason;
  EXPECT_EQ(node->get<double>("clock_rate_hz"), 1000.0);
  EXPECT_EQ(node->get<double>("muscle_state_rate_hz"), 200.0);
}

TEST(PlantSimNode, DrivesTheUnchangedVehicleCanAdapterOnSimTime) {
  auto sim_context = test::loopback_context(kAdapterDomain, "sim");
  auto adapter_context = test::loopback_context(kAdapterDomain, "adapter");
  auto probe_context = test::loopback_context(kAdapterDomain, "probe");
  Collector<ddc_msgs::msg::VehicleState> vehicle(probe_context, "vehicle/state", core::qos::kSensor.with_depth(10000));
  Collector<DiagnosticArray> diagnostics(probe_context, "diagnostics", core::qos::kEvent);
  const std::uint16_t port = [] {
    can::UdpTransport probe({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
    return probe.local_port();
  }();
  auto adapter = core::make_node<vehicle_can_adapter::VehicleCanAdapterNode>(
      adapter_context,
      core::NodeOptions{"vca_on_sim", {param("dbc_file", config("coms.dbc")), param("checks_file", config("coms_checks.yaml")),
                                       param("udp.port", std::int64_t{port}), param("use_sim_time", true),
                                       param("stale_timeout_s", 0.1)}});
  auto sim = make_sim(sim_context, "sim_for_vca", {param("udp.remote_port", std::int64_t{port})});
  ASSERT_TRUE(adapter->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(adapter->trigger(core::Transition::Activate).succeeded());
  ASSERT_TRUE(sim->trigger(core::Transition::Configure).succeeded());
  ASSERT_TRUE(vehicle.wait_matched()) << "vehicle/state not discovered within 10 s";
  ASSERT_TRUE(sim->trigger(core::Transition::Activate).succeeded());

  // vehicle/state stamped in the plant's sim time, valid, at rest on the roller.
  const auto late = vehicle.wait_for(
      [](const auto& s) { return s.valid() && seconds(s.stamp()) >= 2.0; }, kLongWait);
  ASSERT_TRUE(late) << "no valid vehicle/state at sim time ≥ 2 s";
  EXPECT_EQ(late->speed_kmh(), 0.0);
  // The adapter reports on a 1 s timer of its (sim-time) clock, so ask while the clock runs.
  const auto adapter_status = find_status(diagnostics, "vca_on_sim", [](const auto& s) {
    const std::string n = test::diagnostic_value(s, "speed_frames");
    return !n.empty() && std::stoul(n) >= 100;
  }, kLongWait);
  ASSERT_TRUE(adapter_status) << "the adapter did not count 100 speed frames";
  EXPECT_EQ(test::diagnostic_value(*adapter_status, "checksum_errors"), "0");
  EXPECT_EQ(test::diagnostic_value(*adapter_status, "counter_errors"), "0");
  // A counter jump says frames were lost before the adapter. On loopback that is only the
  // socket's buffer overflowing while the adapter's thread was held off the CPU (seen under
  // ASan at load 5): the cannelloni sequence then shows the lost datagrams (one frame each).
  // Any frame the counters call lost must be a datagram the transport saw lost, else the sim's
  // counters are wrong.
  const auto count = [&](const char* key) { return std::stoull(test::diagnostic_value(*adapter_status, key)); };
  EXPECT_LE(count("frames_lost"), count("transport_datagrams_lost"))
      << "counter jumps (" << count("counter_jumps") << ") not explained by lost datagrams";
  EXPECT_EQ(test::diagnostic_value(*adapter_status, "transport_malformed"), "0");
  EXPECT_EQ(test::diagnostic_value(*adapter_status, "transport_out_of_order"), "0");
  EXPECT_EQ(test::diagnostic_value(*adapter_status, "frames_ignored"), "0");
  ASSERT_TRUE(sim->trigger(core::Transition::Deactivate).succeeded());
  ASSERT_TRUE(adapter->trigger(core::Transition::Deactivate).succeeded());
}

}  // namespace
}  // namespace ddc::plant_sim
