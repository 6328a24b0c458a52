#include "ddc/can/socketcan_transport.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>

#include "socket_util.hpp"

namespace ddc::can {

SocketCanTransport::SocketCanTransport(SocketCanOptions options) : options_(std::move(options)) {
  if (options_.interface.empty() || options_.interface.size() >= IFNAMSIZ) {
    throw TransportError("socketcan: interface name '" + options_.interface + "' is empty or too long");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    if (err == EAFNOSUPPORT) {
      throw SocketCanUnavailable("socketcan: cannot open a CAN socket for interface '" + options_.interface +
                                 "': socket(PF_CAN) failed: " + detail::errno_text(err) +
                                 " (this kernel has no SocketCAN support; load the can and can_raw modules)");
    }
    throw TransportError("socketcan: socket(PF_CAN) for '" + options_.interface + "' failed: " + detail::errno_text(err));
  }
  const unsigned index = ::if_nametoindex(options_.interface.c_str());
  if (index == 0) fail("no such interface", errno);

  if (!options_.filters.empty()) {
    std::vector<can_filter> filters;
    for (const CanFilter& f : options_.filters) {
      const canid_t flag = f.extended ? CAN_EFF_FLAG : 0;
      filters.push_back(can_filter{f.id | flag, f.mask | CAN_EFF_FLAG});  // the id kind must match too
    }
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
      fail("CAN_RAW_FILTER", errno);
    }
  }
  const can_err_mask_t err_mask = options_.receive_error_frames ? CAN_ERR_MASK : 0;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    fail("CAN_RAW_ERR_FILTER", errno);
  }
  const int on = 1;
  if (options_.enable_fd && ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
    fail("CAN_RAW_FD_FRAMES (does the interface support CAN FD?)", errno);
  }
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0) fail("SO_TIMESTAMP", errno);

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) fail("bind", errno);
}

SocketCanTransport::~SocketCanTransport() { close(); }

void SocketCanTransport::fail(const std::string& what, int err) {
  close();
  throw TransportError("socketcan '" + options_.interface + "': " + what + ": " + detail::errno_text(err));
}

void SocketCanTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SocketCanTransport::send(const CanFrame& frame) {
  if (options_.listen_only) {
    throw TransportError("socketcan '" + options_.interface + "': listen-only, refusing to send frame " +
                         format_id(frame));
  }
  if (fd_ < 0) throw TransportError("socketcan '" + options_.interface + "': send on a closed transport");
  frame.validate();
  if (frame.fd && !options_.enable_fd) {
    throw TransportError("socketcan '" + options_.interface + "': CAN FD frame but enable_fd is off");
  }
  canfd_frame out{};
  out.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0U) | (frame.rtr ? CAN_RTR_FLAG : 0U) |
               (frame.error ? CAN_ERR_FLAG : 0U);
  out.len = frame.length;
  if (frame.fd) out.flags = static_cast<__u8>((frame.bitrate_switch ? CANFD_BRS : 0) | (frame.error_passive ? CANFD_ESI : 0));
  std::copy_n(frame.data.begin(), frame.length, out.data);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;  // a can_frame is a canfd_frame prefix
  const ssize_t n = ::write(fd_, &out, size);
  if (n != static_cast<ssize_t>(size)) {
    throw TransportError("socketcan '" + options_.interface + "': write failed: " + detail::errno_text(errno));
  }
  ++stats_.frames_sent;
}

ReceiveResult SocketCanTransport::receive(std::chrono::milliseconds timeout) {
  ReceiveResult result;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (fd_ < 0) {
      result.status = ReceiveStatus::kClosed;
      return result;
    }
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, detail::poll_timeout_ms(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      throw TransportError("socketcan '" + options_.interface + "': poll failed: " + detail::errno_text(errno));
    }
    if (ready == 0) {
      result.status = ReceiveStatus::kTimeout;
      return result;
    }
    canfd_frame in{};
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timeval))> control{};
    iovec iov{&in, sizeof in};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      throw TransportError("socketcan '" + options_.interface + "': recvmsg failed: " + detail::errno_text(errno));
    }
    if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
      ++stats_.malformed;
      continue;
    }
    CanFrame& f = result.frame;
    f = CanFrame{};
    f.fd = n == static_cast<ssize_t>(CANFD_MTU);
    f.extended = (in.can_id & CAN_EFF_FLAG) != 0;
    f.rtr = (in.can_id & CAN_RTR_FLAG) != 0;
    f.error = (in.can_id & CAN_ERR_FLAG) != 0;
    f.id = in.can_id & (f.extended || f.error ? CAN_EFF_MASK : CAN_SFF_MASK);
    f.length = std::min<std::uint8_t>(in.len, f.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN);
    if (f.fd) {
      f.bitrate_switch = (in.flags & CANFD_BRS) != 0;
      f.error_passive = (in.flags & CANFD_ESI) != 0;
    }
    std::copy_n(in.data, f.length, f.data.begin());
    f.timestamp = detail::receive_timestamp(msg);
    ++stats_.frames_received;
    result.status = ReceiveStatus::kFrame;
    return result;
  }
}

}  // namespace ddc::can
