// bench_runtime: round trips between two processes over loopback UDP and over SHM (data-sharing
// off), through the ddc runtime and, in the same run, through bare Fast DDS entities with the
// same QoS. Each benchmark forks/execs its echo peer (this program with --peer).
//
//   bench_runtime                          every benchmark, 3 rounds, then the ratio table
//   bench_runtime --rounds=5               5 rounds (each round runs every variant once)
//   bench_runtime --benchmark_filter=Udp   one transport
// Variants, for pub/sub (ping → echo node → pong) and request/reply (client → service):
//   bare     Fast DDS entities with listeners, the sample handled on the DDS thread
//   default  the runtime as every node gets it (Dispatch::Executor, idle spin on)
//   nospin   the same with Executor::set_idle_spin(0): the executor sleeps as soon as it is idle
//   inline   Dispatch::InlineWhenIdle (callbacks on the DDS thread when the node is idle)
// The machine's load changes from one second to the next, so the variants run interleaved, one
// round after another, and each variant is compared with the bare run of its own round.
// Counters: median_us and p99_us of the round-trip time; the reported time is the mean. At the
// end: per transport and pattern the median over rounds of each variant's median, and of its
// ratio to bare in the same round.
//
//   --round_trips=N   round trips per benchmark (default 5000)
//   --gap_us=N        each round trip starts N µs after the last one ended (default 0: back to
//                     back). --gap_us=20000 --round_trips=500 is a 50 Hz stream: the threads and
//                     CPUs sit idle between samples, as in the running stack.
// In a DDC_LATENCY_TRACE build (build-trace) every pub/sub benchmark also prints where its round
// trip goes, from timestamps both processes take (steady clock, shared across processes; medians
// and p99 over the round trips): the ping's write() call; ping written -> the echo's DDS thread
// has it; the echo's hand-off (that DDS thread posts the sample, the executor runs the callback;
// 0 for bare and inline, which call back on the DDS thread); echo callback -> the ping side's
// DDS thread has the pong (the pong's write and its DDS hop); the ping side's hand-off; ping
// callback -> the measuring thread is awake.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <condition_variable>
#include <fstream>
#include <map>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench_step_times.hpp"
#include "ddc/core/latency_trace.hpp"
#include "ddc/core/runtime/node.hpp"

namespace {

using namespace std::chrono_literals;
namespace core = ddc::core;
namespace fdds = eprosima::fastdds::dds;
using Request = ddc_srvs::srv::GetState_Request;
using Reply = ddc_srvs::srv::GetState_Response;
using Ping = ddc_msgs::msg::Counter;

constexpr auto kMatchTimeout = 10s;  // discovery outliers of ~3 s happen (notes §3)
constexpr auto kReplyTimeout = 1s;
constexpr int kWarmup = 200;
constexpr int kRoundTrips = 5000;
/// --round_trips, --gap_us (see the file comment).
int g_round_trips = kRoundTrips;
std::chrono::microseconds g_gap{0};

#if DDC_LATENCY_TRACE
constexpr bool kStages = true;
#else
constexpr bool kStages = false;
#endif

/// Per round trip (keyed by the ping's count), the times one process took, steady-clock ns;
/// what each of a, b, c means depends on the side (see where add() is called). Written to a file
/// by the peer at exit and read back by the measuring side.
class StageLog {
 public:
  struct Row {
    std::uint64_t count = 0;
    std::int64_t a = 0, b = 0, c = 0;
  };
  void add(std::uint64_t count, std::int64_t a, std::int64_t b, std::int64_t c) {
    std::lock_guard lock(mutex_);
    rows_.push_back({count, a, b, c});
  }
  std::map<std::uint64_t, Row> by_count() {
    std::lock_guard lock(mutex_);
    std::map<std::uint64_t, Row> out;
    for (const Row& r : rows_) out.emplace(r.count, r);
    return out;
  }
  void clear() {
    std::lock_guard lock(mutex_);
    rows_.clear();
  }
  void write(const std::string& path) {
    std::ofstream out(path + ".tmp", std::ios::trunc);
    std::lock_guard lock(mutex_);
    for (const Row& r : rows_) out << r.count << ' ' << r.a << ' ' << r.b << ' ' << r.c << '\n';
    out.close();
    std::rename((path + ".tmp").c_str(), path.c_str());
  }
  /// The rows of a file write() wrote (none when it is missing).
  static std::map<std::uint64_t, Row> read(const std::string& path) {
    std::map<std::uint64_t, Row> out;
    std::ifstream in(path);
    Row r;
    while (in >> r.count >> r.a >> r.b >> r.c) out.emplace(r.count, r);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<Row> rows_;
};
/// The echo side (a: its DDS thread handed the ping over, b: the callback starts) and the ping
/// side (a: the pong handed over, b: the callback starts; and the measuring thread's a: before
/// write(), b: after it, c: awake with the pong).
StageLog g_echo_stages, g_pong_stages, g_main_stages;

using ddc::bench::percentile;
/// When a DDS thread handed the running callback over (the callback's own start when none did).
std::int64_t handed_over_or(std::int64_t now) {
  const std::int64_t at = core::trace::handed_over_ns();
  return at != 0 ? at : now;
}
// The runtime's command QoS (reliable, volatile, keep-last 10) is used by both implementations.
constexpr core::QosProfile kQos = core::qos::kCommand;

const char* transport_name(core::Transport t) { return t == core::Transport::Shm ? "shm" : "udp"; }

core::ContextOptions context_options(core::Transport transport, int domain, const std::string& name) {
  core::ContextOptions o;
  o.domain_id = domain;
  o.name = name;
  o.transport = transport;
  o.data_sharing = false;
  return o;
}

template <class Predicate>
bool wait_for(Predicate done, std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// --- bare Fast DDS ------------------------------------------------------------------------------

/// A participant with the same transport, QoS and data-sharing setting as the runtime's.
class BareParticipant {
 public:
  BareParticipant(core::Transport transport, int domain) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos q = factory->get_default_participant_qos();
    q.transport().use_builtin_transports = false;
    if (transport == core::Transport::Shm) {
      q.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    } else {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList.emplace_back("127.0.0.1");
      q.transport().user_transports.push_back(udp);
    }
    participant_ = factory->create_participant(domain, q);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  ~BareParticipant() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  fdds::Topic* topic(const std::string& name, fdds::TypeSupport type) {
    type.register_type(participant_);
    return participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  fdds::DataWriter* writer(fdds::Topic* t, fdds::DataWriterListener* l = nullptr) {
    fdds::DataWriterQos q = publisher_->get_default_datawriter_qos();
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = kQos.depth;
    q.data_sharing().off();
    return publisher_->create_datawriter(t, q, l);
  }
  fdds::DataReader* reader(fdds::Topic* t, fdds::DataReaderListener* l) {
    fdds::DataReaderQos q = subscriber_->get_default_datareader_qos();
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = kQos.depth;
    q.data_sharing().off();
    return subscriber_->create_datareader(t, q, l);
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

/// Takes every T and hands it to a callback (on the DDS thread).
template <class T>
class TakeListener : public fdds::DataReaderListener {
 public:
  explicit TakeListener(std::function<void(const T&)> f) : f_(std::move(f)) {}
  void on_data_available(fdds::DataReader* reader) override {
    T sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) f_(sample);
    }
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    matched = s.current_count;
  }
  std::atomic<int> matched{0};

 private:
  std::function<void(const T&)> f_;
};

class MatchListener : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    matched = s.current_count;
  }
  std::atomic<int> matched{0};
};

// --- the echo peers ------------------------------------------------------------------------------

class EchoNode : public core::Node {
 public:
  EchoNode(std::shared_ptr<core::Context> c, core::NodeOptions o, core::Dispatch dispatch, bool spin)
      : Node(std::move(c), std::move(o)), dispatch_(dispatch) {
    if (!spin) executor().set_idle_spin(std::chrono::nanoseconds(0));
  }
  CallbackReturn on_activate(State) override {
    pong_ = create_publisher<Ping>("bench/pong", kQos);
    ping_ = create_subscription<Ping>("bench/ping", kQos, [this](const Ping& p) {
      if (kStages) {
        const std::int64_t now = core::trace::now_ns();
        g_echo_stages.add(p.count(), handed_over_or(now), now, 0);
      }
      pong_->publish(p);
    }, dispatch_);
    echo_ = create_service<Request, Reply>("bench/echo", [](const Request&) { return Reply(); }, dispatch_);
    return CallbackReturn::Success;
  }

 private:
  core::Dispatch dispatch_;
  std::shared_ptr<core::Publisher<Ping>> pong_;
  std::shared_ptr<core::Subscription<Ping>> ping_;
  std::shared_ptr<core::Service<Request, Reply>> echo_;
};

volatile std::sig_atomic_t g_stop = 0;

/// @p stages_file: where the echo's stage times go at exit (a DDC_LATENCY_TRACE build).
int run_peer(const std::string& mode, core::Transport transport, int domain, const std::string& stages_file) {
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (mode != "bare") {
    auto context = core::Context::create(context_options(transport, domain, "bench_peer"));
    auto node = core::make_node<EchoNode>(context, {"bench_echo", {}},
                                          mode == "inline" ? core::Dispatch::InlineWhenIdle : core::Dispatch::Executor,
                                          mode != "nospin");
    node->trigger(core::Transition::Configure);
    node->trigger(core::Transition::Activate);
    while (!g_stop) std::this_thread::sleep_for(10ms);
    if (kStages) g_echo_stages.write(stages_file);  // the measuring side sends no more pings
    return 0;
  }
  BareParticipant p(transport, domain);
  fdds::DataWriter* pong = p.writer(p.topic("rt/bench/pong", fdds::TypeSupport(new ddc_msgs::msg::CounterPubSubType())));
  TakeListener<Ping> ping_listener([&](const Ping& m) {
    if (kStages) {
      const std::int64_t now = core::trace::now_ns();
      g_echo_stages.add(m.count(), now, now, 0);
    }
    pong->write(const_cast<Ping*>(&m));
  });
  p.reader(p.topic("rt/bench/ping", fdds::TypeSupport(new ddc_msgs::msg::CounterPubSubType())), &ping_listener);
  fdds::DataWriter* reply = p.writer(p.topic("rr/bench/echoReply", fdds::TypeSupport(new ddc_srvs::srv::GetState_ResponsePubSubType())));
  TakeListener<Request> request_listener([&](const Request& r) {
    Reply out;
    out.id(r.id());
    reply->write(&out);
  });
  p.reader(p.topic("rq/bench/echoRequest", fdds::TypeSupport(new ddc_srvs::srv::GetState_RequestPubSubType())),
           &request_listener);
  while (!g_stop) std::this_thread::sleep_for(10ms);
  if (kStages) g_echo_stages.write(stages_file);  // the measuring side sends no more pings
  return 0;
}

/// The echo peer process of one benchmark.
class Peer {
 public:
  Peer(const std::string& mode, core::Transport transport, int domain)
      : stages_file_("/tmp/bench_runtime_stages_" + std::to_string(getpid()) + "_" + std::to_string(domain)) {
    const std::string d = std::to_string(domain);
    pid_ = fork();
    if (pid_ == 0) {
      execl("/proc/self/exe", "bench_runtime", "--peer", mode.c_str(), transport_name(transport), d.c_str(),
            stages_file_.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~Peer() { stop(); }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  /// The echo's stage times (after stop(); a DDC_LATENCY_TRACE build), the file removed.
  std::map<std::uint64_t, StageLog::Row> stages() {
    auto rows = StageLog::read(stages_file_);
    std::remove(stages_file_.c_str());
    return rows;
  }

 private:
  std::string stages_file_;
  pid_t pid_ = -1;
};

// --- the measuring side --------------------------------------------------------------------------

/// Round-trip times of g_round_trips calls of @p round_trip (after kWarmup, each g_gap after the
/// last), reported as counters.
template <class F>
void measure(benchmark::State& state, F&& round_trip) {
  // A peer writer may match a moment after ours did, so a first echo can be lost: allow a few.
  int lost = 0;
  for (int i = 0; i < kWarmup; ++i) {
    if (!round_trip() && ++lost > 3) {
      state.SkipWithError("no echo within 1 s during warm-up, 4 times");
      return;
    }
  }
  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(g_round_trips));
  g_echo_stages.clear();
  g_pong_stages.clear();
  g_main_stages.clear();
  for (auto _ : state) {
    if (g_gap.count() > 0) std::this_thread::sleep_for(g_gap);
    const auto t0 = std::chrono::steady_clock::now();
    if (!round_trip()) {
      state.SkipWithError("no echo within 1 s");
      return;
    }
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
    state.SetIterationTime(dt.count());
    rtt_us.push_back(dt.count() * 1e6);
  }
  state.counters["median_us"] = percentile(rtt_us, 0.5);
  state.counters["p99_us"] = percentile(rtt_us, 0.99);
}

/// A fresh domain per benchmark run (repetitions included), in [170, 231]: above the tests'
/// domains and below the largest id UDP ports allow (232).
int next_domain() {
  static int runs = 0;
  return 170 + (static_cast<int>(getpid()) + runs++) % 62;
}

/// Waits for one sample whose count is @p expected.
class Mailbox {
 public:
  void put(std::uint64_t value) {
    {
      std::lock_guard lock(mutex_);
      last_ = value;
    }
    changed_.notify_one();
  }
  bool wait_for(std::uint64_t expected) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, kReplyTimeout, [&] { return last_ == expected; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::uint64_t last_ = 0;
};

class PingNode : public core::Node {
 public:
  PingNode(std::shared_ptr<core::Context> c, core::NodeOptions o, Mailbox* mailbox, core::Dispatch dispatch,
           bool spin)
      : Node(std::move(c), std::move(o)) {
    if (!spin) executor().set_idle_spin(std::chrono::nanoseconds(0));
    ping_ = create_publisher<Ping>("bench/ping", kQos);
    pong_ = create_subscription<Ping>("bench/pong", kQos, [mailbox](const Ping& p) {
      if (kStages) {
        const std::int64_t now = core::trace::now_ns();
        g_pong_stages.add(p.count(), handed_over_or(now), now, 0);
      }
      mailbox->put(p.count());
    }, dispatch);
  }
  std::shared_ptr<core::Publisher<Ping>> ping_;
  std::shared_ptr<core::Subscription<Ping>> pong_;
};

/// The variants of the file comment; the peer process gets the name as its mode.
enum class Variant { Bare, Default, NoSpin, Inline };
const char* variant_name(Variant v) {
  switch (v) {
    case Variant::Bare: return "bare";
    case Variant::Default: return "default";
    case Variant::NoSpin: return "nospin";
    case Variant::Inline: return "inline";
  }
  return "?";
}
core::Dispatch dispatch_of(Variant v) { return v == Variant::Inline ? core::Dispatch::InlineWhenIdle : core::Dispatch::Executor; }

/// One ping → pong: writes @p ping with @p count, waits for the pong; files the measuring side's
/// stage times.
template <class Write>
bool ping_round_trip(Ping& ping, std::uint64_t count, Write write, Mailbox& mailbox) {
  ping.count(count);
  const std::int64_t before = kStages ? core::trace::now_ns() : 0;
  write();
  const std::int64_t after = kStages ? core::trace::now_ns() : 0;
  const bool ok = mailbox.wait_for(count);
  if (kStages) g_main_stages.add(count, before, after, core::trace::now_ns());
  return ok;
}

/// The stage table of the file comment, for the round trips both sides recorded.
void print_stages(const std::string& label, const std::map<std::uint64_t, StageLog::Row>& echo) {
  if (!kStages) return;
  const auto main = g_main_stages.by_count();
  const auto pong = g_pong_stages.by_count();
  struct Stage {
    const char* label;
    std::vector<double> us;
  };
  std::vector<Stage> stages = {{"ping write() call", {}},
                               {"ping written -> echo's DDS thread has it", {}},
                               {"echo hand-off to its executor", {}},
                               {"echo callback -> ping side's DDS thread has the pong", {}},
                               {"ping side's hand-off to its executor", {}},
                               {"ping callback -> measuring thread awake", {}},
                               {"round trip", {}}};
  for (const auto& [count, m] : main) {
    const auto e = echo.find(count);
    const auto p = pong.find(count);
    if (e == echo.end() || p == pong.end()) continue;
    const std::int64_t t[] = {m.a, m.b, e->second.a, e->second.b, p->second.a, p->second.b, m.c};
    const auto us = [](std::int64_t from, std::int64_t to) { return static_cast<double>(to - from) * 1e-3; };
    stages[0].us.push_back(us(t[0], t[1]));
    stages[1].us.push_back(us(t[0], t[2]));
    stages[2].us.push_back(us(t[2], t[3]));
    stages[3].us.push_back(us(t[3], t[4]));
    stages[4].us.push_back(us(t[4], t[5]));
    stages[5].us.push_back(us(t[5], t[6]));
    stages[6].us.push_back(us(t[0], t[6]));
  }
  std::printf("  stages of %s pub/sub (%zu round trips; µs, median / p99)\n", label.c_str(), stages[6].us.size());
  for (const Stage& st : stages) {
    if (st.us.empty()) continue;
    std::printf("    %-54s %8.1f %8.1f\n", st.label, percentile(st.us, 0.5), percentile(st.us, 0.99));
  }
  std::fflush(stdout);
}

void BM_RuntimePubSub(benchmark::State& state, core::Transport transport, Variant variant) {
  const int domain = next_domain();
  Peer peer(variant_name(variant), transport, domain);
  Mailbox mailbox;
  auto node = core::make_node<PingNode>(core::Context::create(context_options(transport, domain, "bench")),
                                        {"bench_ping", {}}, &mailbox, dispatch_of(variant),
                                        variant != Variant::NoSpin);
  node->trigger(core::Transition::Configure);
  node->trigger(core::Transition::Activate);
  if (!wait_for([&] { return node->ping_->matched_subscriptions() > 0 && node->pong_->matched_publishers() > 0; },
                kMatchTimeout)) {
    state.SkipWithError("peer not matched within 10 s");
    return;
  }
  Ping ping;
  std::uint64_t count = 0;
  measure(state, [&] { return ping_round_trip(ping, ++count, [&] { node->ping_->publish(ping); }, mailbox); });
  node.reset();
  peer.stop();
  print_stages(std::string(transport_name(transport)) + " " + variant_name(variant), peer.stages());
}

void BM_RuntimeRequestReply(benchmark::State& state, core::Transport transport, Variant variant) {
  const int domain = next_domain();
  Peer peer(variant_name(variant), transport, domain);
  auto context = core::Context::create(context_options(transport, domain, "bench"));
  core::Client<Request, Reply> client(context, "bench/echo");
  if (!client.wait_for_service(kMatchTimeout)) {
    state.SkipWithError("peer service not matched within 10 s");
    return;
  }
  measure(state, [&] {
    try {
      client.call(Request(), kReplyTimeout);
      return true;
    } catch (const core::ServiceError&) {
      return false;
    }
  });
}

void BM_BarePubSub(benchmark::State& state, core::Transport transport) {
  const int domain = next_domain();
  Peer peer("bare", transport, domain);
  BareParticipant p(transport, domain);
  Mailbox mailbox;
  MatchListener ping_match;
  fdds::DataWriter* ping_writer =
      p.writer(p.topic("rt/bench/ping", fdds::TypeSupport(new ddc_msgs::msg::CounterPubSubType())), &ping_match);
  TakeListener<Ping> pong_listener([&](const Ping& m) {
    if (kStages) {
      const std::int64_t now = core::trace::now_ns();
      g_pong_stages.add(m.count(), now, now, 0);
    }
    mailbox.put(m.count());
  });
  p.reader(p.topic("rt/bench/pong", fdds::TypeSupport(new ddc_msgs::msg::CounterPubSubType())), &pong_listener);
  if (!wait_for([&] { return ping_match.matched > 0 && pong_listener.matched > 0; }, kMatchTimeout)) {
    state.SkipWithError("peer not matched within 10 s");
    return;
  }
  Ping ping;
  std::uint64_t count = 0;
  measure(state, [&] { return ping_round_trip(ping, ++count, [&] { ping_writer->write(&ping); }, mailbox); });
  peer.stop();
  print_stages(std::string(transport_name(transport)) + " bare", peer.stages());
}

void BM_BareRequestReply(benchmark::State& state, core::Transport transport) {
  const int domain = next_domain();
  Peer peer("bare", transport, domain);
  BareParticipant p(transport, domain);
  Mailbox mailbox;
  MatchListener request_match;
  fdds::DataWriter* request_writer = p.writer(
      p.topic("rq/bench/echoRequest", fdds::TypeSupport(new ddc_srvs::srv::GetState_RequestPubSubType())), &request_match);
  TakeListener<Reply> reply_listener([&](const Reply& r) { mailbox.put(static_cast<std::uint64_t>(r.id().sequence_number())); });
  p.reader(p.topic("rr/bench/echoReply", fdds::TypeSupport(new ddc_srvs::srv::GetState_ResponsePubSubType())),
           &reply_listener);
  if (!wait_for([&] { return request_match.matched > 0 && reply_listener.matched > 0; }, kMatchTimeout)) {
    state.SkipWithError("peer not matched within 10 s");
    return;
  }
  Request request;
  std::int64_t sequence = 0;
  measure(state, [&] {
    request.id().sequence_number(++sequence);
    request_writer->write(&request);
    return mailbox.wait_for(static_cast<std::uint64_t>(sequence));
  });
}

/// Construction of a bare Node (its services, lifecycle/parameter/diagnostics endpoints) in an
/// existing Context: what every component pays at start, participant creation excluded.
void BM_NodeCreation(benchmark::State& state) {
  auto context = core::Context::create(context_options(core::Transport::UdpLoopback, next_domain(), "bench"));
  std::vector<double> ms;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto node = core::make_node<core::Node>(context, {"bench_node", {}});
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
    state.SetIterationTime(dt.count());
    ms.push_back(dt.count() * 1e3);
  }
  state.counters["min_ms"] = *std::min_element(ms.begin(), ms.end());
  state.counters["max_ms"] = *std::max_element(ms.begin(), ms.end());
}
BENCHMARK(BM_NodeCreation)->Iterations(10)->UseManualTime()->Unit(benchmark::kMillisecond);

/// The floor under every hand-off from a DDS thread to a node's executor, without DDS: one
/// thread wakes another, which was asleep, on this machine. Per iteration the benchmark thread
/// sleeps 1 ms (the other thread falls asleep), takes the time, and wakes the other thread,
/// which takes the time again; the counters are the median and p99 of that delay.
///   /condvar   a std::condition_variable (the kernel's futex wake-up and one context switch)
///   /executor  Executor::post() to an executor without its idle spin (what a node's
///              subscription pays when its executor sleeps)
void BM_ThreadHandOff(benchmark::State& state, bool executor) {
  std::vector<double> us;
  us.reserve(2000);
  std::mutex mutex;
  std::condition_variable woken;
  std::int64_t posted = 0, seen = 0;
  core::Executor runner("bench_handoff");
  runner.set_idle_spin(std::chrono::nanoseconds(0));
  std::thread waiter;
  bool stop = false;
  if (executor) {
    runner.start();
  } else {
    waiter = std::thread([&] {
      std::unique_lock lock(mutex);
      for (;;) {
        woken.wait(lock, [&] { return stop || posted != seen; });
        if (stop) return;
        seen = posted;
        const std::int64_t now = core::trace::now_ns();
        us.push_back(static_cast<double>(now - posted) * 1e-3);
      }
    });
  }
  for (auto _ : state) {
    std::this_thread::sleep_for(1ms);
    const std::int64_t at = core::trace::now_ns();
    if (executor) {
      runner.post([&us, at] { us.push_back(static_cast<double>(core::trace::now_ns() - at) * 1e-3); });
    } else {
      {
        std::lock_guard lock(mutex);
        posted = at;
      }
      woken.notify_one();
    }
    state.SetIterationTime(1e-3);
  }
  if (executor) {
    runner.run_sync([] {}, 1s);  // the last task has run
    runner.stop();
  } else {
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    woken.notify_one();
    waiter.join();
  }
  if (us.empty()) return;
  state.counters["median_us"] = percentile(us, 0.5);
  state.counters["p99_us"] = percentile(us, 0.99);
}
BENCHMARK_CAPTURE(BM_ThreadHandOff, condvar, false)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ThreadHandOff, executor, true)->Iterations(2000)->UseManualTime()->Unit(benchmark::kMicrosecond);

/// Per "transport pattern variant": the median of each round, in run order.
std::map<std::string, std::vector<double>>& medians() {
  static std::map<std::string, std::vector<double>> m;
  return m;
}

/// Runs @p bench and files its median under @p key (skipped runs file nothing).
template <class F>
void run_and_file(benchmark::State& state, const std::string& key, F bench) {
  bench(state);
  if (const auto it = state.counters.find("median_us"); it != state.counters.end() && !state.error_occurred()) {
    medians()[key].push_back(it->second.value);
  }
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

double load_average_1m() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return load;
}

/// The table at the end: one line per transport and pattern.
void print_ratios(int rounds, double load_before, double load_after) {
  std::printf("\nRound-trip medians [µs], median over %d round(s); ratio = variant / bare of the same round, "
              "median over rounds (load1 %.2f before, %.2f after)\n",
              rounds, load_before, load_after);
  std::printf("%-4s %-14s %8s %8s %6s %8s %6s %8s %6s\n", "", "", "bare", "default", "ratio", "nospin", "ratio",
              "inline", "ratio");
  for (const char* transport : {"udp", "shm"}) {
    for (const char* pattern : {"pub/sub", "request/reply"}) {
      const std::string prefix = std::string(transport) + " " + pattern + " ";
      const std::vector<double>& bare = medians()[prefix + "bare"];
      if (bare.empty()) continue;
      std::printf("%-4s %-14s %8.1f", transport, pattern, median_of(bare));
      for (const char* variant : {"default", "nospin", "inline"}) {
        const std::vector<double>& v = medians()[prefix + variant];
        std::vector<double> ratios;
        for (std::size_t r = 0; r < std::min(v.size(), bare.size()); ++r) ratios.push_back(v[r] / bare[r]);
        if (v.empty()) std::printf(" %8s %6s", "-", "-");
        else std::printf(" %8.1f %6.2f", median_of(v), median_of(ratios));
      }
      std::printf("\n");
    }
  }
}

/// Every variant of every transport and pattern, @p rounds times, interleaved.
void register_benchmarks(int rounds) {
  for (int round = 1; round <= rounds; ++round) {
    for (const core::Transport transport : {core::Transport::UdpLoopback, core::Transport::Shm}) {
      for (const Variant variant : {Variant::Bare, Variant::Default, Variant::NoSpin, Variant::Inline}) {
        for (const bool request_reply : {false, true}) {
          const std::string key = std::string(transport_name(transport)) + (request_reply ? " request/reply " : " pub/sub ") +
                                  variant_name(variant);
          const std::string name = std::string(request_reply ? "RequestReply/" : "PubSub/") + transport_name(transport) +
                                   "/" + variant_name(variant) + "/round:" + std::to_string(round);
          benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& state) {
            run_and_file(state, key, [&](benchmark::State& s) {
              if (variant == Variant::Bare) {
                request_reply ? BM_BareRequestReply(s, transport) : BM_BarePubSub(s, transport);
              } else {
                request_reply ? BM_RuntimeRequestReply(s, transport, variant) : BM_RuntimePubSub(s, transport, variant);
              }
            });
          })->Iterations(g_round_trips)->UseManualTime()->Unit(benchmark::kMicrosecond);
        }
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 6 && std::strcmp(argv[1], "--peer") == 0) {
    const core::Transport transport = std::strcmp(argv[3], "shm") == 0 ? core::Transport::Shm : core::Transport::UdpLoopback;
    return run_peer(argv[2], transport, std::atoi(argv[4]), argv[5]);
  }
  int rounds = 3;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const auto whole = [&](const char* flag, long low, long high, long& out) {
      const std::size_t n = std::strlen(flag);
      if (std::strncmp(argv[i], flag, n) != 0) return false;
      char* end = nullptr;
      out = std::strtol(argv[i] + n, &end, 10);
      if (end == argv[i] + n || *end != '\0' || out < low || out > high) {
        std::fprintf(stderr, "bench_runtime: %s: expected a whole number in [%ld, %ld]\n", argv[i], low, high);
        std::exit(2);
      }
      return true;
    };
    long value = 0;
    if (whole("--rounds=", 1, 100, value)) {
      rounds = static_cast<int>(value);
    } else if (whole("--round_trips=", 10, 1'000'000, value)) {
      g_round_trips = static_cast<int>(value);
    } else if (whole("--gap_us=", 0, 1'000'000, value)) {
      g_gap = std::chrono::microseconds(value);
    } else {
      args.push_back(argv[i]);
    }
  }
  int args_count = static_cast<int>(args.size());
  benchmark::Initialize(&args_count, args.data());
  if (benchmark::ReportUnrecognizedArguments(args_count, args.data())) return 2;
  register_benchmarks(rounds);
  const double load_before = load_average_1m();
  benchmark::RunSpecifiedBenchmarks();
  print_ratios(rounds, load_before, load_average_1m());
  benchmark::Shutdown();
  return 0;
}
