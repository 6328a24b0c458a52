#pragma once
/// @file udp_transport.hpp
/// @brief CAN over UDP in the cannelloni format: interoperates with `cannelloni -I vcan0`.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "ddc/can/transport.hpp"

namespace ddc::can {

struct UdpTransportOptions {
  std::string bind_host = "127.0.0.1";  ///< local address to receive on (IPv4 literal)
  std::uint16_t bind_port = 0;          ///< 0 = ephemeral (see UdpTransport::local_port)
  std::string remote_host;              ///< where send() goes; empty = send() throws
  std::uint16_t remote_port = 0;
  /// SO_RCVBUF to ask for [bytes]: datagrams that arrive while the socket's buffer is full are
  /// dropped by the kernel (TransportStats::lost counts them from the sequence gap). 0 = the
  /// kernel's default; the kernel caps a request at net.core.rmem_max (see receive_buffer_bytes()).
  int receive_buffer_bytes = 0;
};

/// One bound UDP socket. Each send() is one datagram with one frame; receive() unpacks
/// datagrams of any frame count. Malformed datagrams are dropped and counted
/// (TransportStats::malformed), sequence gaps counted, never thrown.
class UdpTransport final : public CanTransport {
 public:
  /// Binds the socket; throws TransportError naming host:port and the errno text.
  explicit UdpTransport(UdpTransportOptions options);
  ~UdpTransport() override;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;

  void send(const CanFrame& frame) override;
  /// Frames get the kernel's receive timestamp (SO_TIMESTAMP).
  ReceiveResult receive(std::chrono::milliseconds timeout) override;
  void close() override;
  TransportStats stats() const override { return stats_; }

  /// The bound port (the ephemeral one when bind_port was 0).
  std::uint16_t local_port() const { return local_port_; }
  /// The socket's receive buffer as the kernel granted it (SO_RCVBUF as read back: Linux reports
  /// twice the usable payload, for its bookkeeping).
  int receive_buffer_bytes() const;

 private:
  void account_sequence(std::uint8_t sequence);

  UdpTransportOptions options_;
  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  std::uint8_t tx_sequence_ = 0;
  std::optional<std::uint8_t> last_rx_sequence_;
  std::deque<CanFrame> pending_;  // frames of a datagram not yet returned
  TransportStats stats_;
};

}  // namespace ddc::can
