#include "ddc/vehicle_can_adapter/receive_transport.hpp"

#include "ddc/can/socketcan_transport.hpp"
#include "ddc/can/udp_transport.hpp"

namespace ddc::vehicle_can_adapter {

TransportKind parse_transport_kind(std::string_view text) {
  if (text == "udp") return TransportKind::kUdp;
  if (text == "socketcan") return TransportKind::kSocketCan;
  if (text == "log") return TransportKind::kLog;
  throw TransportConfigError("transport = '" + std::string(text) + "': must be one of udp, socketcan, log");
}

std::unique_ptr<can::CanTransport> open_receive_transport(const TransportConfig& config,
                                                          std::optional<can::ReplayClock> replay_clock) {
  switch (config.kind) {
    case TransportKind::kUdp: {
      if (config.udp_port == 0) throw TransportConfigError("udp.port = 0: must be 1..65535");
      can::UdpTransportOptions options;
      options.bind_host = config.udp_bind_host;
      options.receive_buffer_bytes = config.udp_receive_buffer_bytes;
      options.bind_port = config.udp_port;
      // No remote: send() throws, so nothing can reach the bus from here.
      return std::make_unique<can::UdpTransport>(options);
    }
    case TransportKind::kSocketCan: {
      if (config.interface.empty()) throw TransportConfigError("interface = '': must name a CAN interface");
      can::SocketCanOptions options;
      options.interface = config.interface;
      options.listen_only = true;
      return std::make_unique<can::SocketCanTransport>(options);
    }
    case TransportKind::kLog: {
      if (config.log_file.empty()) throw TransportConfigError("log.file = '': must name a candump -L file");
      return std::make_unique<can::LogReplayTransport>(std::make_unique<can::CandumpReader>(config.log_file),
                                                       std::move(replay_clock), config.log_interface);
    }
  }
  throw TransportConfigError("transport: unknown kind");
}

}  // namespace ddc::vehicle_can_adapter
