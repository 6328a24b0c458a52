#pragma once
// Shared by the benchmarks that run nodes over DDS and CAN on this machine (bench_adapters,
// bench_stack): a loopback-only context and a free UDP port for the CAN-over-UDP link.

#include <cstdint>

#include "ddc/can/udp_transport.hpp"
#include "ddc/core/runtime/context.hpp"

namespace ddc::bench {

/// A UDP port on 127.0.0.1 that the OS just handed out (bound to 0, then released).
inline std::uint16_t free_udp_port() {
  can::UdpTransport probe({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
  return probe.local_port();
}

/// Context options for domain @p domain, UDP on the loopback interface only.
inline core::ContextOptions loopback(int domain, const char* name) {
  core::ContextOptions o;
  o.domain_id = domain;
  o.name = name;
  o.transport = core::Transport::UdpLoopback;
  return o;
}

}  // namespace ddc::bench
