// SocketCAN needs a kernel with AF_CAN and, for the traffic tests, a vcan0 interface
// (ip link add dev vcan0 type vcan && ip link set up vcan0). Where either is missing the tests
// skip with the transport's own error message.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "ddc/can/socketcan_transport.hpp"

namespace ddc::can {
namespace {

using std::chrono::milliseconds;

constexpr milliseconds kReceiveTimeout{2000};

SocketCanOptions options(std::string interface, bool listen_only = false, bool enable_fd = false,
                         std::vector<CanFilter> filters = {}) {
  SocketCanOptions o;
  o.interface = std::move(interface);
  o.listen_only = listen_only;
  o.enable_fd = enable_fd;
  o.filters = std::move(filters);
  return o;
}

// Opens vcan0 or skips the calling test with the transport's reason.
#define OPEN_VCAN_OR_SKIP(var, ...)                                 \
  std::unique_ptr<SocketCanTransport> var;                          \
  try {                                                             \
    var = std::make_unique<SocketCanTransport>(options(__VA_ARGS__)); \
  } catch (const TransportError& e) {                               \
    GTEST_SKIP() << e.what();                                       \
  }

TEST(SocketCan, UnavailableKernelOrInterfaceIsNamedInTheError) {
  try {
    SocketCanTransport t(options("ddc_no_such0"));
    FAIL() << "opened a non-existent interface";
  } catch (const SocketCanUnavailable& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'ddc_no_such0'"), std::string::npos) << what;
    EXPECT_NE(what.find("socket(PF_CAN) failed"), std::string::npos) << what;
    GTEST_SKIP() << what;
  } catch (const TransportError& e) {
    // AF_CAN exists: the unknown interface itself must be named.
    EXPECT_EQ(std::string(e.what()), "socketcan 'ddc_no_such0': no such interface: No such device");
  }
}

TEST(SocketCan, RejectsAnInvalidInterfaceName) {
  EXPECT_THROW(SocketCanTransport(options(std::string(40, 'x'))), TransportError);
}

TEST(SocketCan, ListenOnlyNeverTransmits) {
  OPEN_VCAN_OR_SKIP(bus, "vcan0", /*listen_only=*/true);
  try {
    bus->send(CanFrame::make(0x123, std::vector<std::uint8_t>{1}));
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()), "socketcan 'vcan0': listen-only, refusing to send frame 123");
  }
}

TEST(SocketCan, RoundTripsFramesOnVcan) {
  OPEN_VCAN_OR_SKIP(rx, "vcan0", false, /*enable_fd=*/true);
  OPEN_VCAN_OR_SKIP(tx, "vcan0", false, /*enable_fd=*/true);
  std::vector<CanFrame> frames = {CanFrame::make(0x1A0, std::vector<std::uint8_t>{4, 0xD2, 5, 0x83}),
                                  CanFrame::make(0x18DAF110, std::vector<std::uint8_t>{1, 2}, true),
                                  CanFrame::make(0x123, std::vector<std::uint8_t>(64, 7), false, true)};
  for (const CanFrame& f : frames) tx->send(f);
  for (const CanFrame& expected : frames) {
    const ReceiveResult r = rx->receive(kReceiveTimeout);
    ASSERT_TRUE(r.ok()) << "no frame on vcan0 within 2 s";
    EXPECT_EQ(r.frame, expected);
    EXPECT_GT(r.frame.timestamp.count(), 0);
  }
}

TEST(SocketCan, KernelFilterPassesOnlyMatchingIds) {
  OPEN_VCAN_OR_SKIP(rx, "vcan0", true, false, {CanFilter{0x1A0, 0x7FF, false}});
  OPEN_VCAN_OR_SKIP(tx, "vcan0");
  tx->send(CanFrame::make(0x1A1, std::vector<std::uint8_t>{1}));
  tx->send(CanFrame::make(0x1A0, std::vector<std::uint8_t>{2}));
  const ReceiveResult r = rx->receive(kReceiveTimeout);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame.id, 0x1A0U);
  EXPECT_EQ(rx->receive(milliseconds(50)).status, ReceiveStatus::kTimeout);
}

}  // namespace
}  // namespace ddc::can
