#include "ddc/core/latency_trace.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

namespace ddc::core::trace {
namespace {

constexpr std::size_t kCapacity = 1U << 16;

struct Slot {
  std::atomic<bool> filled{false};
  Record record;
};

struct Store {
  std::array<Slot, kCapacity> slots;
  std::atomic<std::size_t> next{0};
  /// Writes the records to $DDC_LATENCY_TRACE_FILE, if set, when the process exits.
  ~Store() {
    const char* path = std::getenv("DDC_LATENCY_TRACE_FILE");
    if (path == nullptr || *path == '\0') return;
    try {
      write_file(path, snapshot());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "latency trace: %s\n", e.what());
    }
  }
};

Store& store() {
  static Store s;
  return s;
}

constexpr std::array<const char*, kHopCount> kNames = {
    "kernel_receive", "udp_receive", "decoded",        "state_written", "controller_read",
    "solve_start",    "solve_end",   "command_written", "muscle_read",  "muscle_command_written"};

}  // namespace

const char* hop_name(Hop hop) { return kNames[static_cast<std::size_t>(hop)]; }

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t steady_from_realtime_ns(std::int64_t realtime_ns) {
  const std::int64_t steady = now_ns();
  const std::int64_t real = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count();
  return realtime_ns - (real - steady);
}

std::int64_t& handed_over_ns() {
  thread_local std::int64_t at = 0;
  return at;
}

void record(Hop hop, std::int64_t key, std::int64_t at_ns) {
  Store& s = store();
  const std::size_t i = s.next.fetch_add(1, std::memory_order_relaxed);
  if (i >= kCapacity) return;
  s.slots[i].record = {hop, key, at_ns};
  s.slots[i].filled.store(true, std::memory_order_release);
}

std::vector<Record> snapshot() {
  Store& s = store();
  const std::size_t n = std::min(s.next.load(std::memory_order_relaxed), kCapacity);
  std::vector<Record> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (s.slots[i].filled.load(std::memory_order_acquire)) out.push_back(s.slots[i].record);
  }
  return out;
}

void write_file(const std::string& path, const std::vector<Record>& records) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    for (const Record& r : records) out << hop_name(r.hop) << ' ' << r.key << ' ' << r.at_ns << '\n';
    if (!out.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp + " to " + path);
}

std::vector<Record> read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read latency trace " + path);
  std::vector<Record> out;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    std::istringstream fields(line);
    std::string name;
    Record r;
    if (!(fields >> name >> r.key >> r.at_ns)) {
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": expected 'hop key at_ns', got '" + line + "'");
    }
    int hop = 0;
    while (hop < kHopCount && name != kNames[static_cast<std::size_t>(hop)]) ++hop;
    if (hop == kHopCount) throw std::runtime_error(path + ":" + std::to_string(line_number) + ": unknown hop '" + name + "'");
    r.hop = static_cast<Hop>(hop);
    out.push_back(r);
  }
  return out;
}

}  // namespace ddc::core::trace
