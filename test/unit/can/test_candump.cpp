#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "ddc/can/candump.hpp"

namespace ddc::can {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

TEST(CandumpLine, ParsesAStandardDataFrame) {
  const LogRecord r = parse_candump_line("(1700000000.123456) can0 123#DEADBEEF");
  EXPECT_EQ(r.interface, "can0");
  EXPECT_EQ(r.frame.timestamp, std::chrono::seconds(1700000000) + std::chrono::microseconds(123456));
  EXPECT_EQ(r.frame.id, 0x123U);
  EXPECT_FALSE(r.frame.extended);
  ASSERT_EQ(r.frame.length, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(r.frame.data[3], 0xEF);
}

TEST(CandumpLine, ParsesExtendedRemoteFdAndErrorFrames) {
  const LogRecord ext = parse_candump_line("(0.5) vcan0 1ABCDEF0#01.02");
  EXPECT_TRUE(ext.frame.extended);
  EXPECT_EQ(ext.frame.id, 0x1ABCDEF0U);
  EXPECT_EQ(ext.frame.length, 2);
  EXPECT_EQ(ext.frame.timestamp, milliseconds(500));

  const LogRecord rtr = parse_candump_line("(1.000000) can0 7FF#R4");
  EXPECT_TRUE(rtr.frame.rtr);
  EXPECT_EQ(rtr.frame.length, 4);

  const LogRecord fd = parse_candump_line("(1.000000) can0 123##3" + std::string(24, 'A'));
  EXPECT_TRUE(fd.frame.fd);
  EXPECT_TRUE(fd.frame.bitrate_switch);
  EXPECT_TRUE(fd.frame.error_passive);
  EXPECT_EQ(fd.frame.length, 12);
  EXPECT_EQ(fd.frame.data[11], 0xAA);

  const LogRecord err = parse_candump_line("(1.000000) can0 20000004#0000000000000000");
  EXPECT_TRUE(err.frame.error);
  EXPECT_EQ(err.frame.id, 0x4U);
}

TEST(CandumpLine, FormatsAsCandumpDoes) {
  CanFrame f = CanFrame::make(0x1A0, std::vector<std::uint8_t>{0x04, 0xD2, 0x05, 0x83});
  f.timestamp = std::chrono::seconds(1700000000) + std::chrono::microseconds(20000);
  EXPECT_EQ(format_candump_line(f, "can0"), "(1700000000.020000) can0 1A0#04D20583");
  f.rtr = true;
  EXPECT_EQ(format_candump_line(f, "can0"), "(1700000000.020000) can0 1A0#R4");
  CanFrame fd = CanFrame::make(0x12345, std::vector<std::uint8_t>(12, 0x11), true, true);
  fd.bitrate_switch = true;
  EXPECT_EQ(format_candump_line(fd, "can1"), "(0000000000.000000) can1 00012345##1" + std::string(24, '1'));
}

TEST(CandumpLog, WriterAndReaderRoundTrip) {
  std::vector<CanFrame> frames;
  frames.push_back(CanFrame::make(0x1A0, std::vector<std::uint8_t>{0x04, 0xD2, 0x05, 0x83}));
  frames.push_back(CanFrame::make(0x1FFFFFFF, std::vector<std::uint8_t>{}, true));
  frames.push_back(CanFrame::make(0x7FF, std::vector<std::uint8_t>(64, 0x5A), false, true));
  CanFrame rtr;
  rtr.id = 0x10;
  rtr.rtr = true;
  rtr.length = 8;
  frames.push_back(rtr);
  CanFrame err;
  err.error = true;
  err.id = 0x04;
  err.length = 8;
  err.data[1] = 0x10;
  frames.push_back(err);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    frames[i].timestamp = std::chrono::seconds(1700000000) + std::chrono::microseconds(20000 * i + 7);
  }

  std::stringstream log;
  CandumpWriter writer(log);
  for (const CanFrame& f : frames) writer.write(f, "vcan0");
  CandumpReader reader(log, "mem.log");
  for (const CanFrame& expected : frames) {
    const std::optional<LogRecord> r = reader.next();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->frame, expected) << format_candump_line(r->frame, "x");
    EXPECT_EQ(r->frame.timestamp, expected.timestamp);
    EXPECT_EQ(r->interface, "vcan0");
  }
  EXPECT_FALSE(reader.next().has_value());
}

struct BadLine {
  const char* name;
  const char* line;
  const char* error;
};

class MalformedCandump : public ::testing::TestWithParam<BadLine> {};

TEST_P(MalformedCandump, IsRejectedWithFileAndLine) {
  std::stringstream log;
  log << "(1.000000) can0 123#00\n\n" << GetParam().line << "\n";
  CandumpReader reader(log, "drive.log");
  ASSERT_TRUE(reader.next().has_value());
  try {
    reader.next();
    FAIL() << "accepted: " << GetParam().line;
  } catch (const CandumpError& e) {
    EXPECT_EQ(std::string(e.what()), GetParam().error);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lines, MalformedCandump,
    ::testing::Values(BadLine{"NoTimestamp", "can0 123#00", "drive.log:3: expected '(' and a timestamp"},
                      BadLine{"BadTimestamp", "(12) can0 123#00", "drive.log:3: timestamp must be (seconds.fraction)"},
                      BadLine{"TimestampOverflow", "(170001100000.0) can0 123#00",
                              "drive.log:3: timestamp seconds too large"},
                      BadLine{"NoHash", "(1.0) can0 12300", "drive.log:3: frame '12300' has no '#'"},
                      BadLine{"IdDigits", "(1.0) can0 1234#00",
                              "drive.log:3: id '1234' must have 3 (standard) or 8 (extended) hex digits"},
                      BadLine{"IdNotHex", "(1.0) can0 12G#00", "drive.log:3: id '12G' is not hexadecimal"},
                      BadLine{"StandardIdRange", "(1.0) can0 800#00", "drive.log:3: standard id '800' exceeds 0x7FF"},
                      BadLine{"OddData", "(1.0) can0 123#ABC", "drive.log:3: odd number of hex digits in data 'ABC'"},
                      BadLine{"TooLong", "(1.0) can0 123#000000000000000000", "drive.log:3: more than 8 data bytes"},
                      BadLine{"FdLength", "(1.0) can0 123##0" "0000000000000000000000",
                              "drive.log:3: 11 data bytes is not a CAN FD length"},
                      BadLine{"RemoteLength", "(1.0) can0 123#R9", "drive.log:3: remote frame length '9' must be one digit 0..8"},
                      BadLine{"NoInterface", "(1.0)", "drive.log:3: missing interface name"},
                      BadLine{"Trailing", "(1.0) can0 123#00 extra",
                              "drive.log:3: unexpected text after the frame: 'extra'"}),
    [](const ::testing::TestParamInfo<BadLine>& param_info) { return std::string(param_info.param.name); });

// A clock that only moves when the replay sleeps on it.
struct FakeClock {
  nanoseconds now{1'000'000};
  std::vector<nanoseconds> sleeps;
  ReplayClock clock() {
    return ReplayClock{[this] { return now; }, [this](nanoseconds d) {
                         sleeps.push_back(d);
                         now += d;
                       }};
  }
};

std::unique_ptr<CandumpReader> reader_of(std::stringstream& log) {
  return std::make_unique<CandumpReader>(log, "replay.log");
}

TEST(LogReplay, ReplaysAsFastAsPossibleWithoutAClock) {
  std::stringstream log("(10.000000) can0 001#01\n(20.000000) can1 002#02\n(30.000000) can0 003#03\n");
  LogReplayTransport replay(reader_of(log), std::nullopt, "can0");
  ReceiveResult r = replay.receive(milliseconds(0));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame.id, 1U);
  r = replay.receive(milliseconds(0));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame.id, 3U) << "can1 frame should be filtered out";
  EXPECT_EQ(replay.receive(milliseconds(0)).status, ReceiveStatus::kEndOfStream);
  EXPECT_THROW(replay.send(r.frame), TransportError);
}

TEST(LogReplay, PacesFramesByTheirTimestampsOnTheInjectedClock) {
  std::stringstream log("(100.000000) can0 001#01\n(100.020000) can0 002#02\n(100.500000) can0 003#03\n");
  FakeClock clock;
  LogReplayTransport replay(reader_of(log), clock.clock());
  ASSERT_TRUE(replay.receive(milliseconds(100)).ok());  // first frame: now
  EXPECT_TRUE(clock.sleeps.empty());
  ASSERT_EQ(replay.receive(milliseconds(100)).frame.id, 2U);  // 20 ms later
  ASSERT_EQ(clock.sleeps.size(), 1U);
  EXPECT_EQ(clock.sleeps[0], milliseconds(20));
  // The third frame is 480 ms later: a 100 ms receive times out after sleeping 100 ms.
  EXPECT_EQ(replay.receive(milliseconds(100)).status, ReceiveStatus::kTimeout);
  EXPECT_EQ(clock.sleeps.back(), milliseconds(100));
  const ReceiveResult third = replay.receive(milliseconds(1000));
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third.frame.id, 3U);
  EXPECT_EQ(clock.sleeps.back(), milliseconds(380));
  EXPECT_EQ(clock.now, nanoseconds(1'000'000) + milliseconds(500));
  replay.close();
  EXPECT_EQ(replay.receive(milliseconds(0)).status, ReceiveStatus::kClosed);
}

TEST(LogReplay, MissingFileIsNamed) {
  try {
    CandumpReader reader(std::string("/nonexistent/drive.log"));
    FAIL();
  } catch (const CandumpError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/drive.log: cannot open candump log");
  }
}

}  // namespace
}  // namespace ddc::can
