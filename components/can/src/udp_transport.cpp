#include "ddc/can/udp_transport.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>

#include "ddc/can/cannelloni.hpp"
#include "socket_util.hpp"

namespace ddc::can {
namespace {

sockaddr_in make_address(const std::string& host, std::uint16_t port, const char* role) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    throw TransportError(std::string("udp: ") + role + " host '" + host + "' is not an IPv4 address");
  }
  return addr;
}

std::string endpoint(const std::string& host, std::uint16_t port) { return host + ":" + std::to_string(port); }

}  // namespace

UdpTransport::UdpTransport(UdpTransportOptions options) : options_(std::move(options)) {
  const sockaddr_in local = make_address(options_.bind_host, options_.bind_port, "bind");
  if (!options_.remote_host.empty()) make_address(options_.remote_host, options_.remote_port, "remote");
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw TransportError("udp: socket() failed: " + detail::errno_text(errno));
  const int on = 1;
  if (options_.receive_buffer_bytes < 0) {
    ::close(fd_);
    fd_ = -1;
    throw TransportError("udp: receive_buffer_bytes = " + std::to_string(options_.receive_buffer_bytes) +
                         ": must be >= 0");
  }
  if (options_.receive_buffer_bytes > 0 &&
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes, sizeof options_.receive_buffer_bytes) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw TransportError("udp: SO_RCVBUF " + std::to_string(options_.receive_buffer_bytes) + ": " + detail::errno_text(err));
  }
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0 ||
      ::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw TransportError("udp: cannot bind " + endpoint(options_.bind_host, options_.bind_port) + ": " +
                         detail::errno_text(err));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_port_ = ntohs(bound.sin_port);
}

UdpTransport::~UdpTransport() { close(); }

int UdpTransport::receive_buffer_bytes() const {
  int bytes = 0;
  socklen_t len = sizeof bytes;
  if (fd_ < 0 || ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, &len) != 0) return 0;
  return bytes;
}

void UdpTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  pending_.clear();
}

void UdpTransport::send(const CanFrame& frame) {
  if (fd_ < 0) throw TransportError("udp: send on a closed transport");
  if (options_.remote_host.empty()) {
    throw TransportError("udp " + endpoint(options_.bind_host, local_port_) + ": no remote host to send to");
  }
  const std::vector<std::uint8_t> datagram = encode_cannelloni(std::span<const CanFrame>(&frame, 1), tx_sequence_);
  const sockaddr_in remote = make_address(options_.remote_host, options_.remote_port, "remote");
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), 0, reinterpret_cast<const sockaddr*>(&remote),
                             sizeof remote);
  if (n != static_cast<ssize_t>(datagram.size())) {
    throw TransportError("udp: sendto " + endpoint(options_.remote_host, options_.remote_port) + " failed: " +
                         detail::errno_text(errno));
  }
  ++tx_sequence_;
  ++stats_.frames_sent;
}

void UdpTransport::account_sequence(std::uint8_t sequence) {
  if (last_rx_sequence_) {
    const auto ahead = static_cast<std::uint8_t>(sequence - *last_rx_sequence_);
    if (ahead == 0 || ahead >= 128) {  // repeated, or behind: a reordered/duplicated datagram
      ++stats_.out_of_order;
      return;
    }
    if (ahead > 1) {
      ++stats_.sequence_gaps;
      stats_.lost += ahead - 1U;
    }
  }
  last_rx_sequence_ = sequence;
}

ReceiveResult UdpTransport::receive(std::chrono::milliseconds timeout) {
  ReceiveResult result;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (fd_ < 0) {
      result.status = ReceiveStatus::kClosed;
      return result;
    }
    if (!pending_.empty()) {
      result.status = ReceiveStatus::kFrame;
      result.frame = pending_.front();
      pending_.pop_front();
      ++stats_.frames_received;
      return result;
    }
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, detail::poll_timeout_ms(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      throw TransportError("udp: poll failed: " + detail::errno_text(errno));
    }
    if (ready == 0) {
      result.status = ReceiveStatus::kTimeout;
      return result;
    }
    std::array<std::uint8_t, 65536> buffer;
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timeval))> control{};
    iovec iov{buffer.data(), buffer.size()};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      throw TransportError("udp: recvmsg failed: " + detail::errno_text(errno));
    }
    const auto stamp = detail::receive_timestamp(msg);
    try {
      CannelloniPacket packet = decode_cannelloni(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)));
      account_sequence(packet.sequence);
      for (CanFrame& f : packet.frames) {
        f.timestamp = stamp;
        pending_.push_back(f);
      }
    } catch (const CannelloniError&) {
      ++stats_.malformed;  // dropped; a bad peer must not stop the stream
    }
  }
}

}  // namespace ddc::can
