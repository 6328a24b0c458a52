// bench_stack: the running stack's sensor-to-command latency and the controller's solve time in
// the running node (issue 6).
//
//   BM_SensorToCommand/ddc:<0|1>/separate_process:<0|1>
//     vehicle_can_adapter and controller, either in this process (each on its own Context, i.e.
//     its own DomainParticipant) or as the real executables in child processes, over loopback
//     UDP (the containers' transport) or, with --dds=shm, shared memory (what Fast DDS's builtin
//     transports pick between processes of one host, so ddc_launch's default).
//     The controller runs on sim time from a `clock` this program publishes, so the benchmark,
//     not the controller's 5 Hz phase, decides when a tick happens. Per iteration k (sim time
//     B_{k−1} until step 4; B_k = k · 0.2 s, the control timer's k-th deadline):
//       1. a fresh musashi/joint_state stamped B_{k−1} (the ankle at the last joint command);
//       2. t0: one COMS_WHEEL_SPEED frame (cannelloni UDP, config/coms.dbc + coms_checks.yaml,
//          a speed different from the previous one) to the adapter;
//       3. t1: this program's vehicle/state reader receives that speed;
//       4. tc: `clock` := B_k, crossing the tick boundary;
//       5. t2: musashi/joint_command stamped B_k arrives;
//       6. controller/status stamped B_k: its speed_kmh tells whether the tick used the new
//          frame (else a miss: the controller's own vehicle/state delivery lost the race
//          against this program's reader and the clock), its solve_time_us is the step's wall
//          time inside the node.
//     A miss is not a fault of the method: the same sample goes to two readers, and nothing
//     orders the controller's copy before the clock this program sends after receiving its own.
//     Misses are counted and left out of state_cmd and frame_cmd (that command did not come
//     from that frame); clock_cmd covers every tick. The controller's stale timeouts are raised to 2 s of sim time (10 ticks) so
//     that a run of misses (seen: up to 4 in a row when the machine is loaded) does not release
//     it: at 0.2 s of sim time per iteration, the shipped 0.3 s would trip on the second.
//     Iterations start 20 ms apart in wall time (the 50 Hz frame period). Counters (µs, median
//     and p99 over the iterations): frame_state (t1−t0), state_cmd (t2−t1), clock_cmd (t2−tc),
//     frame_cmd (t2−t0), solve (status.solve_time_us); counts:
//     misses, state_lost (vehicle/state never reached this program), clock_resent (the
//     best-effort clock sample was sent again; that iteration is left out of the latencies),
//     status_lost, unstepped (ticks that did not run the mode's controller); load1 (the 1 min
//     load average when the benchmark started). The reported time is the mean of t2−t0.
//     ddc:0 is pid1; ddc:1 is DDC-Net (the paper's shape, trained here with ddcnet::train on a
//     synthetic stream, loaded from model_file).
//
//   BM_SensorToCommandContainer/ddc:<0|1>
//     The same, with vehicle_can_adapter and controller loaded (load_node, activate) into one
//     ddc_container child process — one participant, the nodes' own executors — to compare
//     with separate_process:1. The muscle_actuator_adapter is not loaded: it would publish
//     musashi/joint_state, which this program publishes itself (step 1), and it is not on the
//     frame → joint_command path.
//
// Per-hop budget: configure with -DDDC_LATENCY_TRACE=ON (e.g. in build-trace) and every run
// ends with a table of the time between consecutive hops of the counted ticks (UDP receive,
// decode, vehicle/state write, controller read, solve, joint_command write; the muscle rows stay
// empty: the muscle_actuator_adapter is not on this path, see below), from timestamps the nodes
// take at each hop (ddc/core/latency_trace.hpp; the children write theirs at exit).
//
// Run: bench_stack [--frame_period_us=N] [--dds=udp|shm] [--benchmark_filter=...]. Domains 190–195, one per benchmark; the CAN UDP
// port comes from the OS.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "bench_loopback.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/controller/controller_node.hpp"
#include "ddc/core/latency_trace.hpp"
#include "ddc/core/parameter_file.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/core/runtime/service.hpp"
#include "ddc/ddcnet/model.hpp"
#include "ddc/ddcnet/train.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"

namespace {

using namespace std::chrono_literals;
namespace core = ddc::core;
namespace can = ddc::can;
using SteadyClock = std::chrono::steady_clock;
using VehicleState = ddc_msgs::msg::VehicleState;
using JointState = ddc_msgs::msg::JointState;
using JointCommand = ddc_msgs::msg::JointCommand;
using ControllerStatus = ddc_msgs::msg::ControllerStatus;
using DiagnosticArray = diagnostic_msgs::msg::DiagnosticArray;
using Clock = rosgraph_msgs::msg::Clock;

constexpr int kIterations = 1000;
/// Iterations start one COMS speed-frame period (50 Hz) apart in wall time, as on the bus: back
/// to back (≈ 0.1 ms each) a thread of the stack that the loaded machine leaves waiting a few
/// ms would miss dozens of ticks in a row, which says nothing about the deployed rates.
constexpr auto kFramePeriod = 20ms;
/// --frame_period_us=N replaces kFramePeriod (e.g. 1000 to see how much of each hop is the
/// wake-up of threads and CPUs that sat idle for 20 ms).
std::chrono::microseconds g_frame_period = kFramePeriod;
/// --dds=udp|shm: the DDS transport between the processes. udp (default) is loopback UDPv4
/// only, the transport of the containers (each has its own /dev/shm); shm is shared memory only,
/// what Fast DDS's builtin transports pick between processes of one host (ddc_launch's default).
core::Transport g_dds = core::Transport::UdpLoopback;
const char* dds_name() { return g_dds == core::Transport::Shm ? "shm" : "udp"; }
/// The profiles file that gives the children g_dds.
std::string dds_profiles_file() {
  return std::string(DDC_CONFIG_DIR) + (g_dds == core::Transport::Shm ? "/dds/shm.xml" : "/dds/udp_loopback.xml");
}
/// Context options for domain @p domain on g_dds (this program's endpoints, in-process nodes).
core::ContextOptions dds_context(int domain, const char* name) {
  core::ContextOptions o = ddc::bench::loopback(domain, name);
  o.transport = g_dds;
  return o;
}
/// The control period of config/controller.yaml (control_rate_hz 5). A sim timer created at
/// sim time 0 has its deadlines at its multiples, and both nodes are activated before the
/// first `clock`, so B_k = k · kTickNs.
constexpr std::int64_t kTickNs = 200'000'000;
/// Speeds 5.00, 5.01, … 14.99, 14.98, … 5.00, 5.01, …: each differs from the previous one by one
/// step. (A saw-tooth's 10 km/h drop in 20 ms is 139 m/s², which the adapter rightly drops as an
/// implausible speed: every run then lost one vehicle/state.)
constexpr double kFirstSpeedKmh = 5.0;
constexpr double kSpeedStepKmh = 0.01;  // the DBC's WHEEL_SPEED resolution
constexpr int kSpeedSteps = 999;        // up to 14.99 km/h, then down again
constexpr double kSameSpeedKmh = 0.005;  // half the resolution
constexpr double kInitialAnkleDeg = 12.0;  // the pedal contact angle (config/plant.yaml)
constexpr const char* kJointName = "ankle_pitch";  // config/controller.yaml joint_name
constexpr auto kDiscoveryTimeout = 20s;  // two child processes starting on a loaded 2-core machine
constexpr auto kSampleTimeout = 1s;
/// A best-effort clock sample is sent again when no joint command follows within this long;
/// far above any tick seen here, so a slow tick is not mistaken for a lost clock.
constexpr auto kClockResend = 250ms;
constexpr auto kCommandTimeout = 5s;
constexpr int kWarmupClean = 20;  // consecutive complete ticks that end the warm-up
constexpr int kWarmupMax = 500;
constexpr int kMaxUnsteppedRun = 5;  // the controller is released: the numbers would be meaningless

std::string config(const std::string& name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

double load_average_1m() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return load;
}

using ddc::bench::free_udp_port;

/// Median and 99th percentile of @p values (0 for none).
struct Percentiles {
  double median = 0;
  double p99 = 0;
};
Percentiles percentiles(std::vector<double> values) {
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  return {values[values.size() / 2], values[std::min(values.size() - 1, values.size() * 99 / 100)]};
}

double micros(SteadyClock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

// --- the model -------------------------------------------------------------------------------

/// A DDC-Net of the paper's shape (N = 30, hidden {80, 50, 20}) trained with ddcnet::train on
/// 60 s (300 ticks) of a synthetic first-order car: the solve time depends on the shape, not on
/// how well the model fits. Written to @p path.
void write_model(const std::string& path) {
  constexpr double kPeriodS = 0.2, kContactDeg = 12.0;
  std::vector<ddc::ddcnet::StreamRow> rows;
  double v = 0, previous_v = 0, previous_u = kContactDeg;
  for (int k = 0; k < 300; ++k) {
    const double u = kContactDeg + 8.0 + 8.0 * std::sin(0.15 * k) + 4.0 * std::sin(0.41 * k);
    ddc::ddcnet::StreamRow r;
    r.time_s = k * kPeriodS;
    r.velocity_kmh = v;
    r.acceleration_mps2 = (v - previous_v) / kPeriodS / 3.6;
    r.joint_angle_deg = previous_u;
    r.joint_velocity_dps = 0;
    r.command_deg = u;
    r.target_kmh = 10.0;
    rows.push_back(r);
    previous_v = v;
    previous_u = u;
    v += kPeriodS * (0.4 * std::max(0.0, u - kContactDeg) - v) / 2.0;
  }
  ddc::ddcnet::NetworkShape shape;
  shape.horizon = 30;
  shape.hidden = {80, 50, 20};
  ddc::ddcnet::TrainOptions options;
  options.epochs = 20;
  options.seed = 1;
  options.dataset_id = "bench_stack synthetic first-order car";
  ddc::ddcnet::save_model(ddc::ddcnet::train(rows, shape, options).model, path);
}

// --- parameters, shared by both ways of running the nodes --------------------------------------

struct StackOptions {
  bool ddc = false;
  bool separate = false;
  bool container = false;  ///< both nodes in one ddc_container child (one participant)
  int domain = 0;
  std::uint16_t can_port = 0;
  std::string model_file;
  std::filesystem::path work_dir;  ///< child logs
};

/// The adapter's command line: the shipped file, absolute paths, the benchmark's port.
std::vector<std::string> adapter_arguments(const StackOptions& o) {
  return {"--params-file", config("vehicle_can_adapter.yaml"),
          "-p", "dbc_file:=" + config("coms.dbc"),
          "-p", "checks_file:=" + config("coms_checks.yaml"),
          "-p", "udp.port:=" + std::to_string(o.can_port),
          // The adapter runs on the wall clock and gets one frame per iteration, not 50 Hz, with
          // pauses between benchmarks: its staleness path is not what is measured here.
          "-p", "stale_timeout_s:=10.0"};
}

/// The controller's command line: the shipped file, sim time, armed at once, the mode.
std::vector<std::string> controller_arguments(const StackOptions& o) {
  std::vector<std::string> a = {"--params-file", config("controller.yaml"),
                                "-p", "use_sim_time:=true",
                                "-p", "arm_on_activate:=true",
                                "-p", std::string("mode:=") + (o.ddc ? "ddc" : "pid1"),
                                "-p", "target_kmh:=10.0",
                                // Sim time moves 0.2 s per iteration: see the file comment.
                                "-p", "stale_timeout_s:=2.0",
                                "-p", "joint_state_timeout_s:=2.0"};
  if (o.ddc) {
    a.push_back("-p");
    a.push_back("model_file:=" + o.model_file);
  }
  return a;
}

/// The same arguments as overrides for an in-process node (the executables' own parser).
std::vector<core::ParameterOverride> overrides_of(const std::vector<std::string>& arguments, std::string_view node) {
  std::vector<const char*> argv = {"bench_stack"};
  for (const std::string& a : arguments) argv.push_back(a.c_str());
  return core::parse_parameter_args(static_cast<int>(argv.size()), argv.data(), node).overrides;
}

// --- the per-hop budget (a DDC_LATENCY_TRACE build) ---------------------------------------------

/// Where child @p name writes its trace records at exit (see ddc/core/latency_trace.hpp).
std::filesystem::path trace_file(const StackOptions& o, const std::string& name) {
  return o.work_dir / (name + "_" + std::to_string(o.domain) + ".trace");
}

/// @p env plus DDC_LATENCY_TRACE_FILE for child @p name (in every build: a child built without
/// the trace writes nothing).
std::map<std::string, std::string> with_trace(std::map<std::string, std::string> env, const StackOptions& o,
                                              const std::string& name) {
  env["DDC_LATENCY_TRACE_FILE"] = trace_file(o, name).string();
  return env;
}

// --- the nodes as child processes ---------------------------------------------------------------

/// A real executable with its output in a log file; SIGTERM (then SIGKILL after 5 s) at the end.
class ChildProcess {
 public:
  ChildProcess(const std::string& program, const std::vector<std::string>& arguments,
               const std::map<std::string, std::string>& environment, std::string log_path)
      : log_path_(std::move(log_path)) {
    // Everything the child needs is built before fork(): only async-signal-safe calls after it.
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry(*e);
      if (!environment.contains(entry.substr(0, entry.find('=')))) env.push_back(entry);
    }
    for (const auto& [key, value] : environment) env.push_back(key + "=" + value);
    std::vector<char*> envp, argv = {const_cast<char*>(program.c_str())};
    for (const std::string& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (std::string& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const int fd = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot create " + log_path_);
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the benchmark
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      execve(program.c_str(), argv.data(), envp.data());
      _exit(127);
    }
    close(fd);
    if (pid_ < 0) throw std::runtime_error("fork failed for " + program);
  }
  ~ChildProcess() { stop(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// True once the child has exited (it should not, before stop()).
  bool exited() {
    if (reaped_) return true;
    int status = 0;
    reaped_ = waitpid(pid_, &status, WNOHANG) == pid_;
    return reaped_;
  }
  void stop() {
    if (pid_ <= 0 || exited()) return;
    kill(pid_, SIGTERM);
    const auto deadline = SteadyClock::now() + 5s;
    while (!exited() && SteadyClock::now() < deadline) std::this_thread::sleep_for(10ms);
    if (!exited()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      reaped_ = true;
    }
  }
  /// The last lines of the child's output, for an error message.
  std::string tail() const {
    std::ifstream in(log_path_);
    std::deque<std::string> lines;
    for (std::string line; std::getline(in, line);) {
      lines.push_back(line);
      if (lines.size() > 5) lines.pop_front();
    }
    std::string text;
    for (const std::string& l : lines) text += l + " | ";
    return text;
  }

 private:
  std::string log_path_;
  pid_t pid_ = -1;
  bool reaped_ = false;
};

// --- the stack under test ---------------------------------------------------------------------

/// vehicle_can_adapter and controller, in this process or as child processes, both activated
/// at construction (the children with --activate).
class Stack {
 public:
  explicit Stack(const StackOptions& o) {
    if (o.container) {
      start_container(o);
      return;
    }
    if (o.separate) {
      const std::map<std::string, std::string> env = {
          {"ROS_DOMAIN_ID", std::to_string(o.domain)},
          {"FASTRTPS_DEFAULT_PROFILES_FILE", dds_profiles_file()}};
      auto with_activate = [](std::vector<std::string> a) {
        a.push_back("--activate");
        return a;
      };
      adapter_process_ = std::make_unique<ChildProcess>(DDC_VEHICLE_CAN_ADAPTER_PATH, with_activate(adapter_arguments(o)),
                                                        with_trace(env, o, "vehicle_can_adapter"),
                                                        (o.work_dir / "vehicle_can_adapter.log").string());
      controller_process_ = std::make_unique<ChildProcess>(DDC_CONTROLLER_PATH, with_activate(controller_arguments(o)),
                                                           with_trace(env, o, "controller"),
                                                           (o.work_dir / "controller.log").string());
      return;
    }
    adapter_ = core::make_node<ddc::vehicle_can_adapter::VehicleCanAdapterNode>(
        core::Context::create(dds_context(o.domain, "vehicle_can_adapter")),
        core::NodeOptions{"vehicle_can_adapter", overrides_of(adapter_arguments(o), "vehicle_can_adapter")});
    controller_ = core::make_node<ddc::controller::ControllerNode>(
        core::Context::create(dds_context(o.domain, "controller")),
        core::NodeOptions{"controller", overrides_of(controller_arguments(o), "controller")});
    for (core::Node* node : {static_cast<core::Node*>(adapter_.get()), static_cast<core::Node*>(controller_.get())}) {
      for (const core::Transition t : {core::Transition::Configure, core::Transition::Activate}) {
        const core::TransitionResult r = node->trigger(t);
        if (!r.succeeded()) throw std::runtime_error(node->name() + ": " + std::string(core::label(t)) + " failed: " + r.reason);
      }
    }
  }
  ~Stack() {
    if (controller_) controller_->trigger(core::Transition::ActiveShutdown);
    if (adapter_) adapter_->trigger(core::Transition::ActiveShutdown);
  }

  /// Empty while every process runs, else what went wrong and the end of its output.
  std::string failure() {
    for (auto* p : {adapter_process_.get(), controller_process_.get(), container_process_.get()}) {
      if (p != nullptr && p->exited()) return "a child process exited: " + p->tail();
    }
    return "";
  }
  /// The end of the child processes' output (empty in-process).
  std::string logs() const {
    if (container_process_) return "container: " + container_process_->tail();
    if (!adapter_process_) return "";
    return "adapter: " + adapter_process_->tail() + " controller: " + controller_process_->tail();
  }

 private:
  std::shared_ptr<ddc::vehicle_can_adapter::VehicleCanAdapterNode> adapter_;
  std::shared_ptr<ddc::controller::ControllerNode> controller_;
  std::unique_ptr<ChildProcess> adapter_process_;
  std::unique_ptr<ChildProcess> controller_process_;
  std::unique_ptr<ChildProcess> container_process_;

  /// ddc_container, then both nodes loaded with the executables' arguments and activated.
  void start_container(const StackOptions& o) {
    const std::map<std::string, std::string> env = {{"ROS_DOMAIN_ID", std::to_string(o.domain)},
                                                    {"FASTRTPS_DEFAULT_PROFILES_FILE", dds_profiles_file()}};
    container_process_ = std::make_unique<ChildProcess>(DDC_CONTAINER_PATH, std::vector<std::string>{"--name", "bench_container"},
                                                        with_trace(env, o, "ddc_container"),
                                                        (o.work_dir / "ddc_container.log").string());
    const auto loader = core::Context::create(dds_context(o.domain, "bench_loader"));
    core::Client<ddc_srvs::srv::LoadNode_Request, ddc_srvs::srv::LoadNode_Response> client(
        loader, "bench_container/_container/load_node");
    const auto load = [&](const std::string& plugin, const std::string& name, const std::vector<std::string>& arguments) {
      ddc_srvs::srv::LoadNode_Request request;
      request.plugin_name(plugin);
      request.node_name(name);
      std::vector<rcl_interfaces::msg::Parameter> parameters;
      for (const core::ParameterOverride& p : overrides_of(arguments, name)) parameters.push_back(core::to_msg(p.parameter));
      request.parameters(parameters);
      request.activate(true);
      const auto reply = client.call(request, 60s);
      if (!reply.success()) throw std::runtime_error("load_node " + plugin + ": " + reply.error_message());
    };
    load("ddc::vehicle_can_adapter::VehicleCanAdapterNode", "vehicle_can_adapter", adapter_arguments(o));
    load("ddc::controller::ControllerNode", "controller", controller_arguments(o));
  }
};

// --- this program's endpoints -------------------------------------------------------------------

/// Every sample of T with its arrival time, taken in the DDS listener (so the benchmark thread's
/// own wake-up is not in the latency).
template <class T>
class Inbox {
 public:
  struct Arrival {
    T sample;
    SteadyClock::time_point at;
  };
  Inbox(std::shared_ptr<core::Context> context, std::string_view topic, const core::QosProfile& qos)
      : subscription_(std::move(context), core::dds_topic_name(topic), qos, [this](const T& m) {
          const SteadyClock::time_point at = SteadyClock::now();
          {
            std::lock_guard lock(mutex_);
            arrivals_.push_back({m, at});
          }
          cv_.notify_one();
        }) {}

  /// The first sample (in arrival order) that satisfies @p match, waiting up to @p timeout;
  /// the samples before it are dropped, those after it kept.
  std::optional<Arrival> wait_for(const std::function<bool(const T&)>& match, SteadyClock::duration timeout) {
    const auto deadline = SteadyClock::now() + timeout;
    std::unique_lock lock(mutex_);
    for (;;) {
      while (!arrivals_.empty()) {
        Arrival a = std::move(arrivals_.front());
        arrivals_.pop_front();
        if (match(a.sample)) return a;
      }
      if (cv_.wait_until(lock, deadline) == std::cv_status::timeout && arrivals_.empty()) return std::nullopt;
    }
  }
  int matched() const { return subscription_.matched_publishers(); }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Arrival> arrivals_;
  core::Subscription<T> subscription_;  // last: its callback uses the members above
};

bool diagnostic_says(const DiagnosticArray& a, const std::string& node, const std::string& key, const std::string& value) {
  for (const auto& s : a.status()) {
    if (s.name() != node) continue;
    for (const auto& kv : s.values()) {
      if (kv.key() == key && kv.value() == value) return true;
    }
  }
  return false;
}

/// One iteration's outcome.
struct Tick {
  bool state_seen = false;    ///< this program received the frame's vehicle/state
  bool resent = false;        ///< the clock sample crossing B_k was sent more than once
  bool status_seen = false;   ///< controller/status of this tick arrived
  bool used_frame = false;    ///< status.speed_kmh is the frame's speed
  bool stepped = false;       ///< the mode's controller ran (solve_time_us > 0)
  std::string mode;
  double frame_state_us = 0, state_cmd_us = 0, clock_cmd_us = 0, frame_cmd_us = 0, solve_us = 0;
  /// For the per-hop table (steady_clock ns): frame sent, this program's vehicle/state arrival,
  /// clock sent, joint_command arrival; the keys the stack's trace records carry.
  std::int64_t t0_ns = 0, state_at_ns = 0, clock_ns = 0, command_at_ns = 0;
  std::int64_t state_key = 0, tick_key = 0;
  /// Everything arrived and the controller stepped (the frame may have missed the tick).
  bool complete() const { return state_seen && !resent && status_seen && stepped; }
  /// "state_seen 1 resent 0 …", for an error message.
  std::string describe() const {
    return "state_seen " + std::to_string(state_seen) + " resent " + std::to_string(resent) + " status_seen " +
           std::to_string(status_seen) + " used_frame " + std::to_string(used_frame) + " stepped " +
           std::to_string(stepped) + " mode '" + mode + "'";
  }
};

/// The benchmark's side of the stack: CAN frames in, clock and joint_state out, the
/// controller's outputs back.
class Driver {
 public:
  Driver(int domain, std::uint16_t can_port)
      : context_(core::Context::create(dds_context(domain, "bench_stack"))),
        clock_(context_, core::dds_topic_name("clock"), core::qos::kClock),
        joint_(context_, core::dds_topic_name("musashi/joint_state"), core::qos::kSensor),
        states_(context_, "vehicle/state", core::qos::kSensor.with_depth(100)),
        commands_(context_, "musashi/joint_command", core::qos::kCommand.with_depth(100)),
        statuses_(context_, "controller/status", core::qos::kSensor.with_depth(100)),
        diagnostics_(context_, "diagnostics", core::qos::kEvent),
        sender_({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "127.0.0.1", .remote_port = can_port}),
        ecu_(can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml"))) {}

  /// Waits until every endpoint is matched and both nodes report `active` (so the controller's
  /// timers started at sim time 0, before the first clock). Empty on success, else why not.
  std::string wait_ready(Stack& stack) {
    const auto deadline = SteadyClock::now() + kDiscoveryTimeout;
    bool adapter_active = false, controller_active = false;
    while (!(adapter_active && controller_active && states_.matched() > 0 && commands_.matched() > 0 &&
             statuses_.matched() > 0 && clock_.matched_subscriptions() > 0 && joint_.matched_subscriptions() > 0)) {
      if (const std::string f = stack.failure(); !f.empty()) return f;
      if (SteadyClock::now() > deadline) {
        return "not ready within 20 s (adapter active " + std::to_string(adapter_active) + ", controller active " +
               std::to_string(controller_active) + "): " + stack.logs();
      }
      if (const auto d = diagnostics_.wait_for([](const DiagnosticArray&) { return true; }, 50ms)) {
        adapter_active = adapter_active || diagnostic_says(d->sample, "vehicle_can_adapter", "state", "active");
        controller_active = controller_active || diagnostic_says(d->sample, "controller", "state", "active");
      }
    }
    return "";
  }

  /// One iteration (see the file comment). Empty @p error on success.
  Tick step(std::string& error) {
    Tick t;
    ++k_;
    const std::int64_t boundary_ns = k_ * kTickNs;
    JointState joint;
    joint.stamp(core::to_time_msg(boundary_ns - kTickNs));
    joint.names({kJointName});
    joint.position_deg({ankle_deg_});
    joint.velocity_dps({0.0});
    joint.position_from_muscles_deg({ankle_deg_});
    joint_.publish(joint);

    const std::int64_t phase = k_ % (2 * kSpeedSteps);
    const std::int64_t step = phase <= kSpeedSteps ? phase : 2 * kSpeedSteps - phase;
    const double speed_kmh = kFirstSpeedKmh + kSpeedStepKmh * static_cast<double>(step);
    next_frame_ = std::max(next_frame_ + g_frame_period, SteadyClock::now());
    std::this_thread::sleep_until(next_frame_);
    const auto t0 = SteadyClock::now();
    sender_.send(ecu_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", speed_kmh}, {"WHEEL_SPEED_STATUS", 0}}));
    const auto state = states_.wait_for(
        [&](const VehicleState& s) { return s.valid() && std::abs(s.speed_kmh() - speed_kmh) < kSameSpeedKmh; },
        kSampleTimeout);
    t.state_seen = state.has_value();

    const auto tc = SteadyClock::now();
    publish_clock(boundary_ns);
    const auto same_tick = [boundary_ns](const auto& m) { return core::from_time_msg(m.stamp()) == boundary_ns; };
    std::optional<Inbox<JointCommand>::Arrival> command;
    for (auto waited = SteadyClock::duration::zero(); !command && waited < kCommandTimeout; waited += kClockResend) {
      if (waited > SteadyClock::duration::zero()) {
        t.resent = true;
        publish_clock(boundary_ns);  // a repeat of a time the node has seen is ignored by it
      }
      command = commands_.wait_for(same_tick, kClockResend);
    }
    if (!command) {
      error = "no joint_command stamped " + std::to_string(static_cast<double>(boundary_ns) * 1e-9) +
              " s within 5 s of the clock";
      return t;
    }
    if (!command->sample.position_deg().empty()) ankle_deg_ = command->sample.position_deg().front();
    if (const auto status = statuses_.wait_for(same_tick, kSampleTimeout)) {
      t.status_seen = true;
      t.mode = status->sample.mode();
      t.solve_us = status->sample.solve_time_us();
      t.stepped = t.solve_us > 0;
      t.used_frame = state && std::abs(status->sample.speed_kmh() - state->sample.speed_kmh()) < 1e-9;
    }
    if (state) {
      t.frame_state_us = micros(state->at - t0);
      t.state_cmd_us = micros(command->at - state->at);
    }
    t.clock_cmd_us = micros(command->at - tc);
    const auto ns = [](SteadyClock::time_point p) {
      return std::chrono::duration_cast<std::chrono::nanoseconds>(p.time_since_epoch()).count();
    };
    t.t0_ns = ns(t0);
    t.clock_ns = ns(tc);
    t.command_at_ns = ns(command->at);
    t.tick_key = boundary_ns;
    if (state) {
      t.state_at_ns = ns(state->at);
      t.state_key = core::from_time_msg(state->sample.stamp());
    }
    t.frame_cmd_us = micros(command->at - t0);
    return t;
  }

 private:
  void publish_clock(std::int64_t ns) {
    Clock c;
    c.clock(core::to_time_msg(ns));
    clock_.publish(c);
  }

  std::shared_ptr<core::Context> context_;
  core::Publisher<Clock> clock_;
  core::Publisher<JointState> joint_;
  Inbox<VehicleState> states_;
  Inbox<JointCommand> commands_;
  Inbox<ControllerStatus> statuses_;
  Inbox<DiagnosticArray> diagnostics_;
  can::UdpTransport sender_;
  can::DbcCodec ecu_;
  std::int64_t k_ = 0;
  SteadyClock::time_point next_frame_{};  ///< when the next frame may go (kFramePeriod apart)
  double ankle_deg_ = kInitialAnkleDeg;  // a perfect actuator: the ankle is at the last command
};

/// A scratch directory for the model and the child logs, removed at exit.
class WorkDir {
 public:
  WorkDir() {
    char path[] = "/tmp/bench_stack_XXXXXX";
    if (mkdtemp(path) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = path;
  }
  ~WorkDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

WorkDir& work_dir() {
  static WorkDir dir;
  return dir;
}

/// The model file, trained on first use.
const std::string& model_file() {
  static const std::string path = [] {
    const std::string p = (work_dir().path() / "bench_stack.model").string();
    write_model(p);
    return p;
  }();
  return path;
}

#if DDC_LATENCY_TRACE
constexpr bool kTraceBuilt = true;
#else
constexpr bool kTraceBuilt = false;
#endif

/// This process's trace records and those the children of @p o wrote.
/// @p first: how many records this process had filed before the run (earlier runs' tick keys
/// repeat).
std::vector<core::trace::Record> trace_records(const StackOptions& o, std::size_t first) {
  std::vector<core::trace::Record> all = core::trace::snapshot();
  all.erase(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(std::min(first, all.size())));
  for (const char* name : {"vehicle_can_adapter", "controller", "ddc_container"}) {
    const std::filesystem::path path = trace_file(o, name);
    if (!std::filesystem::exists(path)) continue;
    try {
      const std::vector<core::trace::Record> r = core::trace::read_file(path.string());
      all.insert(all.end(), r.begin(), r.end());
    } catch (const std::exception& e) {
      std::printf("  (trace of %s unreadable: %s)\n", name, e.what());
    }
  }
  return all;
}

/// The per-hop budget of the counted ticks: for each hop the time since the previous one
/// (median, p99 over the ticks where both were recorded).
void print_hop_table(const std::string& name, const std::vector<Tick>& ticks,
                     const std::vector<core::trace::Record>& records) {
  using core::trace::Hop;
  std::map<std::pair<int, std::int64_t>, std::int64_t> at;  // (hop, key) → first time
  for (const core::trace::Record& r : records) at.emplace(std::make_pair(static_cast<int>(r.hop), r.key), r.at_ns);
  const auto find = [&](Hop hop, std::int64_t key) -> std::optional<std::int64_t> {
    const auto it = at.find({static_cast<int>(hop), key});
    if (it == at.end()) return std::nullopt;
    return it->second;
  };
  struct Row {
    const char* label;
    std::vector<double> us;
  };
  // Each step: a label and how to get its two times from a tick (empty when not recorded).
  using Time = std::optional<std::int64_t>;
  struct Step {
    const char* label;
    std::function<Time(const Tick&)> from, to;
  };
  const auto state_hop = [&](Hop h) { return [&, h](const Tick& t) { return find(h, t.state_key); }; };
  const auto tick_hop = [&](Hop h) { return [&, h](const Tick& t) { return find(h, t.tick_key); }; };
  const auto own = [](std::int64_t Tick::*field) { return [field](const Tick& t) -> Time { return t.*field; }; };
  const std::vector<Step> steps = {
      {"frame sent -> adapter socket (kernel stamp)", own(&Tick::t0_ns), state_hop(Hop::KernelReceive)},
      {"socket -> adapter UDP receive (reader wakes)", state_hop(Hop::KernelReceive), state_hop(Hop::UdpReceive)},
      {"UDP receive -> decoded", state_hop(Hop::UdpReceive), state_hop(Hop::Decoded)},
      {"decoded -> vehicle/state written", state_hop(Hop::Decoded), state_hop(Hop::StateWritten)},
      {"vehicle/state written -> controller read", state_hop(Hop::StateWritten), state_hop(Hop::ControllerRead)},
      {"  (vehicle/state written -> bench read)", state_hop(Hop::StateWritten), own(&Tick::state_at_ns)},
      {"bench clock sent -> solve start", own(&Tick::clock_ns), tick_hop(Hop::SolveStart)},
      {"solve start -> solve end", tick_hop(Hop::SolveStart), tick_hop(Hop::SolveEnd)},
      {"solve end -> joint_command written", tick_hop(Hop::SolveEnd), tick_hop(Hop::CommandWritten)},
      {"joint_command written -> bench read", tick_hop(Hop::CommandWritten), own(&Tick::command_at_ns)},
      {"joint_command written -> muscle adapter read", tick_hop(Hop::CommandWritten), tick_hop(Hop::MuscleRead)},
      {"muscle adapter read -> muscle_command written", tick_hop(Hop::MuscleRead), tick_hop(Hop::MuscleCommandWritten)},
      {"frame sent -> vehicle/state written", own(&Tick::t0_ns), state_hop(Hop::StateWritten)},
      {"frame sent -> joint_command bench read", own(&Tick::t0_ns), own(&Tick::command_at_ns)},
  };
  std::printf("\nPer-hop budget, %s (%zu counted ticks; µs between the two events, steady clock across processes)\n",
              name.c_str(), ticks.size());
  std::printf("  %-48s %9s %9s %6s\n", "hop", "median", "p99", "n");
  for (const Step& step : steps) {
    std::vector<double> us;
    for (const Tick& t : ticks) {
      const Time a = step.from(t), b = step.to(t);
      if (a && b && *a != 0 && *b != 0) us.push_back(static_cast<double>(*b - *a) * 1e-3);
    }
    if (us.empty()) {
      std::printf("  %-48s %9s %9s %6d  (not recorded)\n", step.label, "-", "-", 0);
      continue;
    }
    const Percentiles p = percentiles(us);
    std::printf("  %-48s %9.1f %9.1f %6zu\n", step.label, p.median, p.p99, us.size());
  }
  std::fflush(stdout);
}

/// One run of the measurement described at the top of the file, for the layout in @p o.
void measure(benchmark::State& state, StackOptions o) {
  o.can_port = free_udp_port();
  o.work_dir = work_dir().path();
  const double load = load_average_1m();
  const std::size_t trace_first = kTraceBuilt ? core::trace::snapshot().size() : 0;
  try {
    if (o.ddc) o.model_file = model_file();
  } catch (const std::exception& e) {
    state.SkipWithError((std::string("model training failed: ") + e.what()).c_str());
    return;
  }
  std::unique_ptr<Driver> driver;
  std::unique_ptr<Stack> stack;
  try {
    // The stack first: in one process Fast DDS hands a sample to the readers of that process in
    // the order they matched, on the writer's thread, so the controller's vehicle/state reader,
    // matched before this program's, gets each sample first. The other way round this
    // program's clock (sent as soon as its own copy arrives) overtook the controller's copy in
    // 946 of 1000 ticks.
    stack = std::make_unique<Stack>(o);
    driver = std::make_unique<Driver>(o.domain, o.can_port);
  } catch (const std::exception& e) {
    state.SkipWithError((std::string("stack did not start: ") + e.what()).c_str());
    return;
  }
  if (const std::string why = driver->wait_ready(*stack); !why.empty()) {
    state.SkipWithError(why.c_str());
    return;
  }
  const std::string expected_mode = o.ddc ? "ddc" : "pid1";
  std::string error;
  // Warm-up: until the controller has armed itself and kWarmupClean ticks in a row were complete.
  int clean = 0, warmup = 0;
  while (clean < kWarmupClean) {
    const Tick t = driver->step(error);
    if (!error.empty() || ++warmup > kWarmupMax) {
      const std::string why = error.empty() ? "no " + std::to_string(kWarmupClean) + " complete ticks in a row within " +
                                                  std::to_string(kWarmupMax) + " warm-up ticks (last: " +
                                                  t.describe() + ")"
                                            : error;
      state.SkipWithError((why + " " + stack->logs()).c_str());
      return;
    }
    clean = t.complete() && t.mode == expected_mode ? clean + 1 : 0;
  }

  std::vector<double> frame_state, state_cmd, clock_cmd, frame_cmd, solve;
  int misses = 0, state_lost = 0, resent = 0, status_lost = 0, unstepped = 0, unstepped_run = 0;
  std::vector<Tick> counted;  // the ticks in frame_cmd, for the per-hop table
  for (auto _ : state) {
    const Tick t = driver->step(error);
    if (!error.empty()) {
      state.SkipWithError((error + " " + stack->logs()).c_str());
      return;
    }
    state.SetIterationTime(t.frame_cmd_us * 1e-6);
    if (!t.state_seen) ++state_lost;
    if (t.resent) ++resent;
    if (!t.status_seen) ++status_lost;
    if (t.status_seen && !t.used_frame && t.state_seen) ++misses;
    if (t.status_seen && !t.stepped) {
      ++unstepped;
      if (++unstepped_run > kMaxUnsteppedRun) {
        state.SkipWithError(("the controller stopped stepping (released?) " + stack->logs()).c_str());
        return;
      }
    } else {
      unstepped_run = 0;
    }
    if (t.stepped) solve.push_back(t.solve_us);
    if (t.state_seen) frame_state.push_back(t.frame_state_us);
    if (!t.resent) clock_cmd.push_back(t.clock_cmd_us);  // the tick's own latency, whatever data it used
    if (t.state_seen && !t.resent && t.used_frame) {
      state_cmd.push_back(t.state_cmd_us);
      frame_cmd.push_back(t.frame_cmd_us);
      counted.push_back(t);
    }
  }
  const auto put = [&](const char* name, const std::vector<double>& values) {
    const Percentiles p = percentiles(values);
    state.counters[std::string(name) + "_med_us"] = p.median;
    state.counters[std::string(name) + "_p99_us"] = p.p99;
  };
  put("frame_state", frame_state);
  put("state_cmd", state_cmd);
  put("clock_cmd", clock_cmd);
  put("frame_cmd", frame_cmd);
  put("solve", solve);
  state.counters["misses"] = misses;
  state.counters["state_lost"] = state_lost;
  state.counters["clock_resent"] = resent;
  state.counters["status_lost"] = status_lost;
  state.counters["unstepped"] = unstepped;
  state.counters["load1"] = load;
  if (kTraceBuilt) {
    // The children write their records when they exit.
    driver.reset();
    stack.reset();
    const std::string layout = std::string(o.ddc ? "ddc" : "pid1") +
                               (o.container ? ", one ddc_container" : o.separate ? ", separate processes" : ", in this process");
    print_hop_table(layout, counted, trace_records(o, trace_first));
  }
}

void BM_SensorToCommand(benchmark::State& state) {
  StackOptions o;
  o.ddc = state.range(0) == 1;
  o.separate = state.range(1) == 1;
  o.domain = 190 + 2 * static_cast<int>(state.range(0)) + static_cast<int>(state.range(1));
  measure(state, o);
}

void BM_SensorToCommandContainer(benchmark::State& state) {
  StackOptions o;
  o.ddc = state.range(0) == 1;
  o.container = true;
  o.domain = 194 + static_cast<int>(state.range(0));
  measure(state, o);
}
BENCHMARK(BM_SensorToCommandContainer)
    ->ArgNames({"ddc"})
    ->Args({0})
    ->Args({1})
    ->Iterations(kIterations)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SensorToCommand)
    ->ArgNames({"ddc", "separate_process"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Iterations(kIterations)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--frame_period_us=", 18) == 0) {
      char* end = nullptr;
      const long us = std::strtol(argv[i] + 18, &end, 10);
      if (*end != '\0' || us < 0 || us > 10'000'000) {
        std::fprintf(stderr, "bench_stack: %s: expected a whole number of µs in [0, 10000000]\n", argv[i]);
        return 1;
      }
      g_frame_period = std::chrono::microseconds(us);
    } else if (std::strncmp(argv[i], "--dds=", 6) == 0) {
      const std::string name = argv[i] + 6;
      if (name != "udp" && name != "shm") {
        std::fprintf(stderr, "bench_stack: %s: expected --dds=udp or --dds=shm\n", argv[i]);
        return 1;
      }
      g_dds = name == "shm" ? core::Transport::Shm : core::Transport::UdpLoopback;
    } else {
      args.push_back(argv[i]);
    }
  }
  argc = static_cast<int>(args.size());
  argv = args.data();
  std::printf("frame period %lld µs, DDS transport %s\n", static_cast<long long>(g_frame_period.count()), dds_name());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
