#pragma once
/// @file
/// Opens the adapter's CAN source. Every transport it opens is receive-only: the adapter never
/// transmits on the vehicle bus (SocketCAN in listen-only mode, UDP without a remote, a log).

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "ddc/can/candump.hpp"
#include "ddc/can/transport.hpp"

namespace ddc::vehicle_can_adapter {

/// A transport setting that cannot work; names the parameter and the value.
class TransportConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TransportKind : std::uint8_t { kUdp, kSocketCan, kLog };

/// "udp", "socketcan", "log". @throws TransportConfigError naming the value and the choices.
TransportKind parse_transport_kind(std::string_view text);

struct TransportConfig {
  TransportKind kind = TransportKind::kUdp;
  std::string interface = "can0";         ///< SocketCAN interface
  std::string udp_bind_host = "127.0.0.1";  ///< IPv4 address the cannelloni datagrams arrive on
  std::uint16_t udp_port = 20000;         ///< cannelloni's default port
  int udp_receive_buffer_bytes = 1 << 20;  ///< SO_RCVBUF request (0 = kernel default)
  std::string log_file;                   ///< candump -L file for kind = kLog
  std::string log_interface;              ///< replay only this interface's records (empty = all)
};

/// Opens the source. @p replay_clock paces a log replay (nullopt = as fast as it is read).
/// @throws TransportConfigError / can::TransportError / can::CandumpError naming the
///         interface, address or file and the cause.
std::unique_ptr<can::CanTransport> open_receive_transport(const TransportConfig& config,
                                                          std::optional<can::ReplayClock> replay_clock);

}  // namespace ddc::vehicle_can_adapter
