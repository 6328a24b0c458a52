#pragma once
/// @file
/// Per-hop timestamps along the sensor-to-command path (issue 14), for bench_stack's budget
/// table. Compiled in only with the CMake option DDC_LATENCY_TRACE=ON (off by default): without
/// it DDC_TRACE() expands to nothing, so the release path carries no trace code at all.
///
/// A process keeps its records in a fixed in-memory array (no allocation, one atomic increment
/// per record) and, when $DDC_LATENCY_TRACE_FILE names a file, writes them there at exit (a
/// text line "hop key at_ns" each, written to a temporary file and renamed). Times are
/// steady_clock (CLOCK_MONOTONIC) ns, which every process on the machine shares, so records of
/// different processes can be subtracted. A key ties the records of one sample together: the
/// vehicle/state stamp up to the controller's read, the control tick's time after it.

#include <cstdint>
#include <string>
#include <vector>

namespace ddc::core::trace {

/// The hops, in path order.
enum class Hop : std::uint8_t {
  KernelReceive,   ///< the CAN datagram reached the adapter's socket (its SO_TIMESTAMP)
  UdpReceive,      ///< the adapter's reader thread has the frame
  Decoded,         ///< the tracker decoded it into a vehicle state
  StateWritten,    ///< vehicle/state handed to DDS (write() returned)
  ControllerRead,  ///< the controller's vehicle/state callback starts
  SolveStart,      ///< the control tick starts
  SolveEnd,        ///< the control law returned
  CommandWritten,  ///< musashi/joint_command handed to DDS
  MuscleRead,      ///< the muscle adapter's joint_command callback starts
  MuscleCommandWritten,  ///< musashi/muscle_command handed to DDS (the first after that command)
};
inline constexpr int kHopCount = 10;
/// "udp_receive", … (the names in the files).
const char* hop_name(Hop hop);

struct Record {
  Hop hop = Hop::KernelReceive;
  std::int64_t key = 0;
  std::int64_t at_ns = 0;
};

/// steady_clock now, in ns.
std::int64_t now_ns();
/// Converts a CLOCK_REALTIME time in ns (a kernel receive stamp) to steady_clock ns (to within
/// the µs or so between the two clock reads).
std::int64_t steady_from_realtime_ns(std::int64_t realtime_ns);

/// On a thread running a subscription callback that a DDS thread handed to the executor
/// (detail::SampleDispatcher with Dispatch::Executor): when that DDS thread posted it, in
/// steady_clock ns; the time the callback was called when it runs where the data arrived
/// (inline, or without an executor). Set only in a DDC_LATENCY_TRACE build (else always 0): how
/// bench_runtime splits a round trip into the DDS hop and the hand-off.
std::int64_t& handed_over_ns();

/// Files a record (any thread, lock-free); records beyond the capacity (65536) are dropped.
void record(Hop hop, std::int64_t key, std::int64_t at_ns);
/// The records of this process so far, in filing order.
std::vector<Record> snapshot();
/// Writes @p records to @p path (atomically: a temporary file, then rename).
void write_file(const std::string& path, const std::vector<Record>& records);
/// The records in a file written by write_file(). @throws std::runtime_error naming the file and
/// line when it cannot be read or a line is malformed.
std::vector<Record> read_file(const std::string& path);

}  // namespace ddc::core::trace

#if defined(DDC_LATENCY_TRACE) && DDC_LATENCY_TRACE
/// Files one record now (only in a DDC_LATENCY_TRACE build).
#define DDC_TRACE(hop, key) ::ddc::core::trace::record(::ddc::core::trace::Hop::hop, (key), ::ddc::core::trace::now_ns())
/// Files one record with a time taken earlier.
#define DDC_TRACE_AT(hop, key, at_ns) ::ddc::core::trace::record(::ddc::core::trace::Hop::hop, (key), (at_ns))
#else
#define DDC_TRACE(hop, key) ((void)0)
#define DDC_TRACE_AT(hop, key, at_ns) ((void)0)
#endif
