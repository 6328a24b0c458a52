#include "ddc/plant_sim/send_transport.hpp"

#include <utility>

#include "ddc/can/socketcan_transport.hpp"
#include "ddc/can/udp_transport.hpp"

namespace ddc::plant_sim {

SendTransportKind parse_send_transport_kind(std::string_view text) {
  if (text == "udp") return SendTransportKind::kUdp;
  if (text == "socketcan") return SendTransportKind::kSocketCan;
  if (text == "log") return SendTransportKind::kLog;
  throw SendTransportConfigError("transport = '" + std::string(text) + "': must be one of udp, socketcan, log");
}

void validate(const SendTransportConfig& c) {
  switch (c.kind) {
    case SendTransportKind::kUdp:
      if (c.udp_bind_host.empty()) throw SendTransportConfigError("udp.bind_host = '': transport = udp needs a local IPv4 address");
      if (c.udp_remote_host.empty()) throw SendTransportConfigError("udp.remote_host = '': transport = udp needs the receiver's IPv4 address");
      if (c.udp_remote_port == 0) throw SendTransportConfigError("udp.remote_port = 0: must be in [1, 65535]");
      break;
    case SendTransportKind::kSocketCan:
      if (c.interface.empty()) throw SendTransportConfigError("interface = '': transport = socketcan needs an interface");
      break;
    case SendTransportKind::kLog:
      if (c.log_file.empty()) throw SendTransportConfigError("log.file = '': transport = log needs a file to write");
      if (c.log_interface.empty()) throw SendTransportConfigError("log.interface = '': a candump line needs an interface name");
      break;
  }
}

std::unique_ptr<can::CanTransport> open_send_transport(const SendTransportConfig& c, bool truncate_log) {
  validate(c);
  switch (c.kind) {
    case SendTransportKind::kUdp:
      return std::make_unique<can::UdpTransport>(can::UdpTransportOptions{
          .bind_host = c.udp_bind_host, .bind_port = 0, .remote_host = c.udp_remote_host, .remote_port = c.udp_remote_port});
    case SendTransportKind::kSocketCan: {
      can::SocketCanOptions o;
      o.interface = c.interface;
      o.listen_only = false;
      o.receive_error_frames = false;  // plant_sim only transmits
      return std::make_unique<can::SocketCanTransport>(std::move(o));
    }
    case SendTransportKind::kLog:
      return std::make_unique<CandumpLogTransport>(c.log_file, c.log_interface, truncate_log);
  }
  throw SendTransportConfigError("transport: unknown kind");
}

CandumpLogTransport::CandumpLogTransport(const std::string& path, std::string interface, bool truncate)
    : file_(path, truncate ? std::ios::out | std::ios::trunc : std::ios::out | std::ios::app),
      path_(path),
      interface_(std::move(interface)) {
  if (!file_) throw can::CandumpError(path + ": cannot open for writing");
  writer_ = std::make_unique<can::CandumpWriter>(file_);
}

void CandumpLogTransport::send(const can::CanFrame& frame) {
  if (!writer_) throw can::TransportError("log " + path_ + ": send on a closed transport");
  try {
    writer_->write(frame, interface_);
  } catch (const can::CandumpError& e) {
    throw can::CandumpError(path_ + ": " + e.what());
  }
  ++stats_.frames_sent;
}

can::ReceiveResult CandumpLogTransport::receive(std::chrono::milliseconds) {
  can::ReceiveResult r;
  r.status = writer_ ? can::ReceiveStatus::kTimeout : can::ReceiveStatus::kClosed;
  return r;
}

void CandumpLogTransport::close() {
  writer_.reset();
  if (file_.is_open()) file_.close();
}

}  // namespace ddc::plant_sim
