#pragma once
/// @file socketcan_transport.hpp
/// @brief Linux SocketCAN raw socket (can0, vcan0, ...).

#include <cstdint>
#include <string>
#include <vector>

#include "ddc/can/transport.hpp"

namespace ddc::can {

/// The kernel cannot open CAN sockets at all (no AF_CAN / can module): socket(PF_CAN) failed
/// with EAFNOSUPPORT. Tests skip on this; code that needs CAN should say so and stop.
class SocketCanUnavailable : public TransportError {
 public:
  using TransportError::TransportError;
};

/// Kernel acceptance filter: a frame passes if (frame_id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;  ///< match extended (29-bit) frames only; else standard only
};

struct SocketCanOptions {
  std::string interface = "can0";
  /// Never transmit: send() throws. For an adapter that must not disturb the car's bus.
  bool listen_only = false;
  bool enable_fd = false;            ///< accept and send CAN FD frames (CAN_RAW_FD_FRAMES)
  bool receive_error_frames = true;  ///< deliver controller error frames (CAN_RAW_ERR_FILTER)
  std::vector<CanFilter> filters;    ///< empty = receive every frame
};

/// A CAN_RAW socket bound to one interface. Frames carry the kernel's receive time
/// (SO_TIMESTAMP).
class SocketCanTransport final : public CanTransport {
 public:
  /// Opens and binds the socket. Throws SocketCanUnavailable if the kernel has no CAN
  /// support, TransportError (naming the interface) for an unknown interface or failed setup.
  explicit SocketCanTransport(SocketCanOptions options);
  ~SocketCanTransport() override;
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  void send(const CanFrame& frame) override;
  ReceiveResult receive(std::chrono::milliseconds timeout) override;
  void close() override;
  TransportStats stats() const override { return stats_; }

 private:
  [[noreturn]] void fail(const std::string& what, int err);

  SocketCanOptions options_;
  int fd_ = -1;
  TransportStats stats_;
};

}  // namespace ddc::can
