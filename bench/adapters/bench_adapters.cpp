// bench_adapters: the adapters' latency and cost.
//   BM_UdpFrameToVehicleState/<where>: a COMS speed frame sent over cannelloni UDP (loopback) until
//     the vehicle/state sample it causes arrives at a subscriber: UDP receive + reader thread +
//     decode/checks + DDS publish + delivery. `separate_process` runs the adapter in a child
//     process (this program with --adapter-peer), as in the deployed stack; `same_process` puts
//     it in this process, on its own participant. Counters: median_us, p99_us, min_us, max_us;
//     the reported time is the mean.
//   BM_TrackerOnFrame, BM_ShaperUpdate: the core logic alone, per call.
// Run: bench_adapters [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "bench_loopback.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/muscle_actuator_adapter/muscle_command_shaper.hpp"
#include "ddc/vehicle_can_adapter/vehicle_can_adapter_node.hpp"
#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

namespace {

using namespace std::chrono_literals;
namespace core = ddc::core;
namespace can = ddc::can;
namespace vca = ddc::vehicle_can_adapter;

constexpr int kWarmup = 100;
constexpr auto kSampleTimeout = 1s;
constexpr auto kDiscoveryTimeout = 10s;

std::string config(const char* name) { return std::string(DDC_CONFIG_DIR) + "/" + name; }

can::DbcCodec coms_codec() {
  return can::DbcCodec(can::load_dbc(config("coms.dbc")), can::load_check_config(config("coms_checks.yaml")));
}

/// Domains 74–79, apart from every test's (the adapters' tests use 60–70) and bench_core's (200+).
int next_domain() {
  static int domain = 74 + static_cast<int>(getpid() % 3) * 2;
  return domain++;
}

using ddc::bench::free_udp_port;
using ddc::bench::loopback;

std::shared_ptr<vca::VehicleCanAdapterNode> start_adapter(std::shared_ptr<core::Context> context, std::uint16_t port) {
  auto param = [](std::string n, core::ParameterValue v) { return core::ParameterOverride{{std::move(n), std::move(v)}, "bench"}; };
  auto node = core::make_node<vca::VehicleCanAdapterNode>(
      std::move(context),
      core::NodeOptions{"vehicle_can_adapter",
                        {param("dbc_file", config("coms.dbc")), param("checks_file", config("coms_checks.yaml")),
                         param("udp.port", std::int64_t{port}), param("stale_timeout_s", 10.0)}});
  if (!node->trigger(core::Transition::Configure).succeeded() || !node->trigger(core::Transition::Activate).succeeded()) {
    return nullptr;
  }
  return node;
}

std::atomic<bool> g_stop{false};

/// The child process: an adapter on @p port until SIGTERM.
int run_adapter_peer(int domain, std::uint16_t port) {
  std::signal(SIGTERM, [](int) { g_stop = true; });
  auto node = start_adapter(core::Context::create(loopback(domain, "bench_adapter")), port);
  if (!node) return 1;
  while (!g_stop) std::this_thread::sleep_for(10ms);
  node->trigger(core::Transition::ActiveShutdown);
  return 0;
}

class AdapterProcess {
 public:
  AdapterProcess(int domain, std::uint16_t port) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string d = std::to_string(domain), p = std::to_string(port);
      execl("/proc/self/exe", "bench_adapters", "--adapter-peer", d.c_str(), p.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~AdapterProcess() {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }

 private:
  pid_t pid_ = -1;
};

/// Counts vehicle/state samples (DDS listener thread) and lets the sender wait for the next.
class StateWaiter {
 public:
  explicit StateWaiter(std::shared_ptr<core::Context> context)
      : subscription_(std::move(context), core::dds_topic_name("vehicle/state"), core::qos::kSensor,
                      [this](const ddc_msgs::msg::VehicleState&) {
                        {
                          std::lock_guard lock(mutex_);
                          ++count_;
                        }
                        cv_.notify_one();
                      }) {}
  std::uint64_t count() {
    std::lock_guard lock(mutex_);
    return count_;
  }
  /// Waits until more than @p seen samples have arrived.
  bool wait_beyond(std::uint64_t seen, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return count_ > seen; });
  }
  bool wait_matched() {
    const auto deadline = std::chrono::steady_clock::now() + kDiscoveryTimeout;
    while (subscription_.matched_publishers() == 0) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t count_ = 0;
  core::Subscription<ddc_msgs::msg::VehicleState> subscription_;
};

void BM_UdpFrameToVehicleState(benchmark::State& state) {
  const bool separate = state.range(0) == 1;
  const int domain = next_domain();
  const std::uint16_t port = free_udp_port();
  std::unique_ptr<AdapterProcess> child;
  std::shared_ptr<vca::VehicleCanAdapterNode> in_process;
  if (separate) {
    child = std::make_unique<AdapterProcess>(domain, port);
  } else {
    in_process = start_adapter(core::Context::create(loopback(domain, "bench_adapter")), port);
    if (!in_process) {
      state.SkipWithError("adapter failed to start");
      return;
    }
  }
  auto context = core::Context::create(loopback(domain, "bench_probe"));
  StateWaiter waiter(context);
  if (!waiter.wait_matched()) {
    state.SkipWithError("vehicle/state not discovered within 10 s");
    return;
  }
  can::UdpTransport sender({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "127.0.0.1", .remote_port = port});
  can::DbcCodec ecu = coms_codec();
  int k = 0;
  const auto send_and_wait = [&] {
    const std::uint64_t seen = waiter.count();
    sender.send(ecu.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", (k++ % 6000) * 0.01}, {"WHEEL_SPEED_STATUS", 0}}));
    return waiter.wait_beyond(seen, kSampleTimeout);
  };
  // The child binds its port a moment after start: the first frames may go nowhere.
  int lost = 0;
  for (int i = 0; i < kWarmup; ++i) {
    if (!send_and_wait() && ++lost > 5) {
      state.SkipWithError("no vehicle/state within 1 s during warm-up, 6 times");
      return;
    }
  }
  std::vector<double> latency_us;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!send_and_wait()) {
      state.SkipWithError("no vehicle/state within 1 s");
      return;
    }
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
    state.SetIterationTime(dt.count());
    latency_us.push_back(dt.count() * 1e6);
  }
  std::sort(latency_us.begin(), latency_us.end());
  state.counters["median_us"] = latency_us[latency_us.size() / 2];
  state.counters["p99_us"] = latency_us[std::min(latency_us.size() - 1, latency_us.size() * 99 / 100)];
  state.counters["min_us"] = latency_us.front();
  state.counters["max_us"] = latency_us.back();
  if (in_process) in_process->trigger(core::Transition::ActiveShutdown);
}
BENCHMARK(BM_UdpFrameToVehicleState)
    ->ArgName("separate_process")
    ->Arg(1)
    ->Arg(0)
    ->Iterations(3000)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void BM_TrackerOnFrame(benchmark::State& state) {
  vca::VehicleStateTracker tracker(coms_codec(), vca::TrackerOptions{});
  can::DbcCodec ecu = coms_codec();
  // Pre-encoded frames with consecutive counters, replayed with consecutive timestamps.
  std::vector<can::CanFrame> frames;
  for (int i = 0; i < 16; ++i) {
    frames.push_back(ecu.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 10.0 + i * 0.1}, {"WHEEL_SPEED_STATUS", 0}}));
  }
  tracker.start(0ns);
  std::int64_t i = 0;
  for (auto _ : state) {
    can::CanFrame& f = frames[static_cast<std::size_t>(i % 16)];
    f.timestamp = std::chrono::nanoseconds(i * 20'000'000);
    benchmark::DoNotOptimize(tracker.on_frame(f, f.timestamp));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TrackerOnFrame);

void BM_ShaperUpdate(benchmark::State& state) {
  std::vector<double> angles;
  std::vector<std::vector<double>> lengths;
  for (int a = -20; a <= 55; ++a) {
    angles.push_back(a);
    lengths.push_back({0.40 + 0.0006 * a, 0.35 - 0.0008 * a, 0.55 - 0.0008 * a});
  }
  ddc::muscle::ShaperOptions o;
  o.tension_limit_n = {700, 700, 700};
  ddc::muscle::MuscleCommandShaper shaper(
      ddc::muscle::MuscleCommandMapper(ddc::muscle::JointMuscleTable({"ta", "sol", "gas"}, angles, lengths),
                                       {0.005, 0.002, 0.002}),
      o);
  std::vector<double> tension = {300, 710, 300}, out(3);
  std::int64_t i = 0;
  for (auto _ : state) {
    const auto now = std::chrono::nanoseconds(i * 10'000'000);
    if (i % 20 == 0) shaper.set_command((i / 20) % 2 == 0 ? 40.0 : 0.0, now, now);
    benchmark::DoNotOptimize(shaper.update(now, tension, out));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ShaperUpdate);

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--adapter-peer") == 0) {
    return run_adapter_peer(std::stoi(argv[2]), static_cast<std::uint16_t>(std::stoi(argv[3])));
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
