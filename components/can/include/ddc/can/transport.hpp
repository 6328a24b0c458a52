#pragma once
/// @file transport.hpp
/// @brief One interface for every way frames reach us: SocketCAN, UDP (cannelloni), log files.

#include <chrono>
#include <cstdint>
#include <stdexcept>

#include "ddc/can/can_frame.hpp"

namespace ddc::can {

/// An I/O failure or misuse of a transport (names the interface/host/file and the cause).
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ReceiveStatus {
  kFrame,        ///< `frame` holds a frame
  kTimeout,      ///< nothing within the timeout
  kEndOfStream,  ///< a finite source (log file) is exhausted
  kClosed,       ///< close() was called
};

struct ReceiveResult {
  ReceiveStatus status = ReceiveStatus::kTimeout;
  CanFrame frame;  ///< valid only for kFrame
  bool ok() const { return status == ReceiveStatus::kFrame; }
};

/// Counters a transport keeps; all monotonic since construction.
struct TransportStats {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t malformed = 0;      ///< datagrams/records rejected as malformed
  std::uint64_t sequence_gaps = 0;  ///< times the sender's sequence number skipped ahead
  std::uint64_t lost = 0;           ///< datagrams the sequence gaps imply were lost
  std::uint64_t out_of_order = 0;   ///< datagrams with a repeated or older sequence number
};

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  /// Sends one frame. Throws TransportError on failure or if this transport cannot send.
  virtual void send(const CanFrame& frame) = 0;
  /// Waits up to `timeout` for one frame (0 = poll). Throws TransportError on an I/O error.
  virtual ReceiveResult receive(std::chrono::milliseconds timeout) = 0;
  /// Releases the socket/file; later receive() returns kClosed, send() throws. Idempotent.
  virtual void close() = 0;
  virtual TransportStats stats() const = 0;
};

}  // namespace ddc::can
