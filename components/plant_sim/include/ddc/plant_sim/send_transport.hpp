#pragma once
/// @file
/// Where plant_sim sends the COMS frames: cannelloni UDP (to vehicle_can_adapter or a
/// cannelloni gateway), a SocketCAN interface, or a candump -L log file. Every transport here
/// is send-only from plant_sim's point of view.

#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "ddc/can/candump.hpp"
#include "ddc/can/transport.hpp"

namespace ddc::plant_sim {

/// A transport setting that cannot work; names the parameter and the value.
class SendTransportConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class SendTransportKind : std::uint8_t { kUdp, kSocketCan, kLog };

/// "udp", "socketcan", "log". @throws SendTransportConfigError naming the value and the choices.
SendTransportKind parse_send_transport_kind(std::string_view text);

struct SendTransportConfig {
  SendTransportKind kind = SendTransportKind::kUdp;
  std::string interface = "can0";            ///< SocketCAN interface (kind = kSocketCan)
  std::string udp_bind_host = "127.0.0.1";   ///< local IPv4 address the datagrams leave from
  std::string udp_remote_host = "127.0.0.1"; ///< IPv4 address of the receiver
  std::uint16_t udp_remote_port = 20000;     ///< vehicle_can_adapter's default udp.port
  std::string log_file;                      ///< candump -L file (kind = kLog)
  std::string log_interface = "can0";        ///< interface name written in each log line
};

/// Checks the settings the chosen kind needs (non-empty interface, host, file; a port ≥ 1).
/// @throws SendTransportConfigError naming the parameter ("udp.remote_host = '': ...").
void validate(const SendTransportConfig& config);

/// Opens the transport. A log file is truncated when @p truncate_log, else appended to (so a
/// deactivate/activate cycle continues the same log).
/// @throws SendTransportConfigError, can::TransportError (SocketCAN: naming the interface;
///         UDP: naming host:port) or can::CandumpError (naming the file).
std::unique_ptr<can::CanTransport> open_send_transport(const SendTransportConfig& config, bool truncate_log);

/// Writes every sent frame as one candump -L line (flushed per line); its timestamp is the
/// frame's (plant_sim stamps frames with sim time). receive() never yields a frame.
class CandumpLogTransport final : public can::CanTransport {
 public:
  /// @throws can::CandumpError naming @p path if it cannot be opened.
  CandumpLogTransport(const std::string& path, std::string interface, bool truncate);
  /// @throws can::TransportError after close(), can::CandumpError if the write fails.
  void send(const can::CanFrame& frame) override;
  /// kClosed after close(), else kTimeout at once: a log has nothing to receive.
  can::ReceiveResult receive(std::chrono::milliseconds timeout) override;
  void close() override;
  can::TransportStats stats() const override { return stats_; }

 private:
  std::ofstream file_;
  std::unique_ptr<can::CandumpWriter> writer_;
  std::string path_;
  std::string interface_;
  can::TransportStats stats_;
};

}  // namespace ddc::plant_sim
