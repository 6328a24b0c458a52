// The adapter's sources are receive-only and reject bad settings by name.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "ddc/can/candump.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/vehicle_can_adapter/receive_transport.hpp"

namespace ddc::vehicle_can_adapter {
namespace {

using namespace std::chrono_literals;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(ReceiveTransport, ParsesTheThreeKinds) {
  EXPECT_EQ(parse_transport_kind("udp"), TransportKind::kUdp);
  EXPECT_EQ(parse_transport_kind("socketcan"), TransportKind::kSocketCan);
  EXPECT_EQ(parse_transport_kind("log"), TransportKind::kLog);
}

TEST(ReceiveTransport, RejectsAnUnknownKindNamingTheChoices) {
  EXPECT_EQ(message_of([] { parse_transport_kind("can"); }),
            "transport = 'can': must be one of udp, socketcan, log");
}

TEST(ReceiveTransport, UdpReceivesButNeverSends) {
  TransportConfig c;
  c.kind = TransportKind::kUdp;
  can::UdpTransport probe({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
  c.udp_port = probe.local_port();
  probe.close();
  auto transport = open_receive_transport(c, std::nullopt);

  can::UdpTransport sender({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "127.0.0.1", .remote_port = c.udp_port});
  const std::uint8_t payload[] = {0xDE, 0xAD};
  const can::CanFrame frame = can::CanFrame::make(0x1A0, payload);
  sender.send(frame);
  const can::ReceiveResult r = transport->receive(2s);
  ASSERT_TRUE(r.ok()) << "no frame over loopback within 2 s";
  EXPECT_EQ(r.frame, frame);
  EXPECT_THROW(transport->send(frame), can::TransportError);
  EXPECT_EQ(transport->stats().frames_sent, 0u);
}

TEST(ReceiveTransport, LogReplaysTheFileAndNeverSends) {
  const auto path = (std::filesystem::temp_directory_path() / "vca_replay_test.log").string();
  {
    std::ofstream out(path);
    out << "(1700000000.000000) can0 1A0#00010203\n(1700000000.020000) can1 1A1#0405\n";
  }
  TransportConfig c;
  c.kind = TransportKind::kLog;
  c.log_file = path;
  c.log_interface = "can0";
  auto transport = open_receive_transport(c, std::nullopt);
  const can::ReceiveResult r = transport->receive(0ms);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame.id, 0x1A0u);
  EXPECT_EQ(r.frame.timestamp, std::chrono::nanoseconds(1700000000000000000LL));
  EXPECT_EQ(transport->receive(0ms).status, can::ReceiveStatus::kEndOfStream) << "can1 is filtered out";
  EXPECT_THROW(transport->send(r.frame), can::TransportError);
  std::remove(path.c_str());
}

TEST(ReceiveTransport, LogNamesAMissingFile) {
  TransportConfig c;
  c.kind = TransportKind::kLog;
  c.log_file = "/nonexistent/drive.log";
  EXPECT_NE(message_of([&] { open_receive_transport(c, std::nullopt); }).find("/nonexistent/drive.log"),
            std::string::npos);
}

TEST(ReceiveTransport, UdpRejectsPortZero) {
  TransportConfig c;
  c.udp_port = 0;
  EXPECT_EQ(message_of([&] { open_receive_transport(c, std::nullopt); }), "udp.port = 0: must be 1..65535");
}

}  // namespace
}  // namespace ddc::vehicle_can_adapter
