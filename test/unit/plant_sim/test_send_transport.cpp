// The send-side transports: cannelloni UDP to a receiver, a candump -L log with sim-time
// stamps, and SocketCAN failing with the interface named; settings checked by name.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>

#include "ddc/can/candump.hpp"
#include "ddc/can/udp_transport.hpp"
#include "ddc/plant_sim/send_transport.hpp"

namespace ddc::plant_sim {
namespace {

using namespace std::chrono_literals;
using Nanos = std::chrono::nanoseconds;

can::CanFrame frame(std::uint32_t id, std::uint8_t first, Nanos stamp) {
  const std::uint8_t payload[] = {first, 0x22, 0x33, 0x44};
  can::CanFrame f = can::CanFrame::make(id, payload);
  f.timestamp = stamp;
  return f;
}

std::string temp_path(const char* name) { return (std::filesystem::temp_directory_path() / name).string(); }

std::string config_error(const SendTransportConfig& c) {
  try {
    validate(c);
  } catch (const SendTransportConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(SendTransport, ParsesTheKindOrNamesTheChoices) {
  EXPECT_EQ(parse_send_transport_kind("udp"), SendTransportKind::kUdp);
  EXPECT_EQ(parse_send_transport_kind("socketcan"), SendTransportKind::kSocketCan);
  EXPECT_EQ(parse_send_transport_kind("log"), SendTransportKind::kLog);
  try {
    parse_send_transport_kind("can");
    ADD_FAILURE();
  } catch (const SendTransportConfigError& e) {
    EXPECT_STREQ(e.what(), "transport = 'can': must be one of udp, socketcan, log");
  }
}

TEST(SendTransport, ValidateNamesTheMissingSetting) {
  SendTransportConfig udp;
  udp.udp_remote_host = "";
  EXPECT_NE(config_error(udp).find("udp.remote_host"), std::string::npos);
  SendTransportConfig log;
  log.kind = SendTransportKind::kLog;
  EXPECT_NE(config_error(log).find("log.file"), std::string::npos);
  SendTransportConfig socketcan;
  socketcan.kind = SendTransportKind::kSocketCan;
  socketcan.interface = "";
  EXPECT_NE(config_error(socketcan).find("interface"), std::string::npos);
  EXPECT_EQ(config_error(SendTransportConfig{}), "accepted");
}

TEST(SendTransport, UdpFramesReachACannelloniReceiver) {
  can::UdpTransport receiver({.bind_host = "127.0.0.1", .bind_port = 0, .remote_host = "", .remote_port = 0});
  SendTransportConfig c;
  c.udp_remote_port = receiver.local_port();
  auto sender = open_send_transport(c, true);
  sender->send(frame(416, 1, 0ns));
  sender->send(frame(417, 2, 0ns));
  for (std::uint8_t first : {1, 2}) {
    const can::ReceiveResult r = receiver.receive(2000ms);
    ASSERT_TRUE(r.ok()) << "no datagram within 2 s";
    EXPECT_EQ(r.frame.data[0], first);
  }
  EXPECT_EQ(sender->stats().frames_sent, 2u);
  EXPECT_EQ(receiver.stats().lost, 0u);
}

TEST(SendTransport, LogWritesCandumpLinesWithTheFrameStampsAndAppendsOnReopen) {
  const std::string path = temp_path("plant_sim_unit_send.log");
  SendTransportConfig c;
  c.kind = SendTransportKind::kLog;
  c.log_file = path;
  c.log_interface = "vcan0";
  {
    auto log = open_send_transport(c, true);
    log->send(frame(416, 1, 20ms));
    log->send(frame(417, 2, 40ms));
    log->close();
    EXPECT_THROW(log->send(frame(416, 3, 60ms)), can::TransportError);
  }
  {
    auto log = open_send_transport(c, false);  // a second activation continues the log
    log->send(frame(418, 3, 60ms));
  }
  can::CandumpReader reader(path);
  const std::uint32_t ids[] = {416, 417, 418};
  const Nanos stamps[] = {20ms, 40ms, 60ms};
  for (int i = 0; i < 3; ++i) {
    const auto record = reader.next();
    ASSERT_TRUE(record.has_value()) << "line " << i + 1;
    EXPECT_EQ(record->interface, "vcan0");
    EXPECT_EQ(record->frame.id, ids[i]);
    EXPECT_EQ(record->frame.timestamp, stamps[i]);
  }
  EXPECT_FALSE(reader.next().has_value());
  {
    auto log = open_send_transport(c, true);  // a new configuration starts a new log
  }
  EXPECT_FALSE(can::CandumpReader(path).next().has_value());
  std::filesystem::remove(path);
}

TEST(SendTransport, LogInAMissingDirectoryFailsNamingTheFile) {
  SendTransportConfig c;
  c.kind = SendTransportKind::kLog;
  c.log_file = "/nonexistent-dir/plant_sim.log";
  try {
    open_send_transport(c, true);
    ADD_FAILURE() << "opened a log in a missing directory";
  } catch (const can::CandumpError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/plant_sim.log"), std::string::npos) << e.what();
  }
}

TEST(SendTransport, SocketCanFailsNamingTheInterface) {
  SendTransportConfig c;
  c.kind = SendTransportKind::kSocketCan;
  c.interface = "vcan_plantsim9";  // exists on no machine
  try {
    open_send_transport(c, true);
    ADD_FAILURE() << "opened a SocketCAN interface that does not exist";
  } catch (const can::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("vcan_plantsim9"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ddc::plant_sim
