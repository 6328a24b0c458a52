#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "ddc/can/cannelloni.hpp"
#include "ddc/can/udp_transport.hpp"

namespace ddc::can {
namespace {

using std::chrono::milliseconds;

// Generous bound for loopback delivery; a passing test never waits this long.
constexpr milliseconds kReceiveTimeout{2000};

std::vector<CanFrame> sample_frames() {
  std::vector<CanFrame> frames;
  frames.push_back(CanFrame::make(0x1A0, std::vector<std::uint8_t>{0x04, 0xD2, 0x05, 0x83}));
  frames.push_back(CanFrame::make(0x18DAF110, std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}, true));
  CanFrame fd = CanFrame::make(0x123, std::vector<std::uint8_t>(48, 0xA5), false, true);
  fd.bitrate_switch = true;
  frames.push_back(fd);
  CanFrame rtr;
  rtr.id = 0x55;
  rtr.rtr = true;
  rtr.length = 3;
  frames.push_back(rtr);
  return frames;
}

TEST(Cannelloni, EncodesTheVersion2WireFormat) {
  const CanFrame f = CanFrame::make(0x18DAF110, std::vector<std::uint8_t>{0xAB, 0xCD}, true);
  const std::vector<std::uint8_t> d = encode_cannelloni(std::span<const CanFrame>(&f, 1), 7);
  // version 2, op DATA 0, seq 7, count 0x0001, id 0x98DAF110 (EFF flag), len 2, data.
  EXPECT_EQ(d, (std::vector<std::uint8_t>{2, 0, 7, 0, 1, 0x98, 0xDA, 0xF1, 0x10, 2, 0xAB, 0xCD}));
  CanFrame fd = CanFrame::make(0x10, std::vector<std::uint8_t>(12, 1), false, true);
  fd.error_passive = true;
  const std::vector<std::uint8_t> e = encode_cannelloni(std::span<const CanFrame>(&fd, 1), 0);
  EXPECT_EQ(e[9], 0x80 | 12);  // FD flag in the length byte
  EXPECT_EQ(e[10], 0x02);      // ESI
  EXPECT_EQ(e.size(), 5U + 4 + 1 + 1 + 12);
}

TEST(Cannelloni, RoundTripsEveryFrameKind) {
  const std::vector<CanFrame> frames = sample_frames();
  const CannelloniPacket p = decode_cannelloni(encode_cannelloni(frames, 200));
  EXPECT_EQ(p.sequence, 200);
  ASSERT_EQ(p.frames.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(p.frames[i], frames[i]) << i;
}

TEST(Cannelloni, RejectsMalformedDatagrams) {
  auto error_of = [](std::vector<std::uint8_t> d) {
    try {
      decode_cannelloni(d);
    } catch (const CannelloniError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error_of({2, 0}), "cannelloni datagram, byte 2: shorter than the 5-byte header");
  EXPECT_EQ(error_of({1, 0, 0, 0, 0}), "cannelloni datagram, byte 0: version 1, expected 2");
  EXPECT_EQ(error_of({2, 1, 0, 0, 0}), "cannelloni datagram, byte 1: op code 1 is not DATA (0)");
  EXPECT_EQ(error_of({2, 0, 0, 0, 2, 0, 0, 1, 0x23, 0}), "cannelloni datagram, byte 3: count 2 exceeds what 10 bytes can hold");
  EXPECT_EQ(error_of({2, 0, 0, 0, 1, 0, 0, 1, 0x23, 4, 1, 2}), "cannelloni datagram, byte 10: frame 0 data truncated");
  EXPECT_EQ(error_of({2, 0, 0, 0, 1, 0, 0, 1, 0x23, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9}),
            "cannelloni datagram, byte 10: frame 0: CAN frame 123: invalid length 9 for classic CAN");
  EXPECT_EQ(error_of({2, 0, 0, 0, 1, 0, 0, 0x08, 0, 0}),
            "cannelloni datagram, byte 10: frame 0: CAN id 0x800 exceeds the 11-bit range");
  EXPECT_EQ(error_of({2, 0, 0, 0, 1, 0, 0, 1, 0x23, 0, 0xFF}), "cannelloni datagram, byte 10: 1 trailing bytes after the last frame");
  EXPECT_EQ(error_of({2, 0, 0, 0, 0}), "accepted");  // an empty DATA packet is legal
}

// A raw UDP socket for injecting datagrams the transport would never produce.
class RawSender {
 public:
  RawSender() : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {}
  ~RawSender() { ::close(fd_); }
  RawSender(const RawSender&) = delete;
  RawSender& operator=(const RawSender&) = delete;
  void send(std::uint16_t port, const std::vector<std::uint8_t>& d) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to),
              static_cast<ssize_t>(d.size()));
  }

 private:
  int fd_;
};

TEST(UdpTransport, RoundTripsFramesOverLoopback) {
  UdpTransport receiver(UdpTransportOptions{"127.0.0.1", 0, "", 0});
  ASSERT_NE(receiver.local_port(), 0);
  UdpTransport sender(UdpTransportOptions{"127.0.0.1", 0, "127.0.0.1", receiver.local_port()});
  const std::vector<CanFrame> frames = sample_frames();
  for (const CanFrame& f : frames) sender.send(f);
  for (const CanFrame& expected : frames) {
    const ReceiveResult r = receiver.receive(kReceiveTimeout);
    ASSERT_TRUE(r.ok()) << "no frame within 2 s";
    EXPECT_EQ(r.frame, expected);
    EXPECT_GT(r.frame.timestamp.count(), 0) << "kernel receive timestamp missing";
  }
  EXPECT_EQ(receiver.stats().frames_received, frames.size());
  EXPECT_EQ(sender.stats().frames_sent, frames.size());
  EXPECT_EQ(receiver.stats().sequence_gaps, 0U);
  EXPECT_EQ(receiver.stats().malformed, 0U);
}

TEST(UdpTransport, UnpacksDatagramsWithSeveralFrames) {
  UdpTransport receiver(UdpTransportOptions{});
  RawSender raw;
  raw.send(receiver.local_port(), encode_cannelloni(sample_frames(), 0));
  for (std::size_t i = 0; i < sample_frames().size(); ++i) ASSERT_TRUE(receiver.receive(kReceiveTimeout).ok()) << i;
}

TEST(UdpTransport, CountsAndDropsGarbageDatagrams) {
  UdpTransport receiver(UdpTransportOptions{});
  RawSender raw;
  raw.send(receiver.local_port(), {'h', 'e', 'l', 'l', 'o'});
  raw.send(receiver.local_port(), {2, 0, 0, 0, 9, 1});
  const CanFrame good = CanFrame::make(0x42, std::vector<std::uint8_t>{1});
  raw.send(receiver.local_port(), encode_cannelloni(std::span<const CanFrame>(&good, 1), 1));
  const ReceiveResult r = receiver.receive(kReceiveTimeout);
  ASSERT_TRUE(r.ok()) << "the valid datagram after the garbage was not delivered";
  EXPECT_EQ(r.frame, good);
  EXPECT_EQ(receiver.stats().malformed, 2U);
}

TEST(UdpTransport, CountsSequenceGaps) {
  UdpTransport receiver(UdpTransportOptions{});
  RawSender raw;
  const CanFrame f = CanFrame::make(0x42, std::vector<std::uint8_t>{1});
  for (std::uint8_t seq : {std::uint8_t{254}, std::uint8_t{255}, std::uint8_t{0}, std::uint8_t{4}, std::uint8_t{5},
                           std::uint8_t{5}, std::uint8_t{9}}) {
    raw.send(receiver.local_port(), encode_cannelloni(std::span<const CanFrame>(&f, 1), seq));
  }
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(receiver.receive(kReceiveTimeout).ok()) << i;
  const TransportStats s = receiver.stats();
  EXPECT_EQ(s.sequence_gaps, 2U);  // 0 → 4 and 5 → 9 (254 → 255 → 0 wraps cleanly)
  EXPECT_EQ(s.lost, 6U);           // 1, 2, 3 and 6, 7, 8
  EXPECT_EQ(s.out_of_order, 1U);   // the repeated 5
}

TEST(UdpTransport, AppliesTheReceiveBufferAndCountsWhatAFullOneDropped) {
  int rmem_max = 0;
  std::ifstream("/proc/sys/net/core/rmem_max") >> rmem_max;
  ASSERT_GT(rmem_max, 0) << "cannot read /proc/sys/net/core/rmem_max";
  UdpTransportOptions big;
  big.receive_buffer_bytes = 1 << 20;
  // Linux caps the request at rmem_max and reports twice what it keeps (its bookkeeping).
  EXPECT_EQ(UdpTransport(big).receive_buffer_bytes(), 2 * std::min(1 << 20, rmem_max));

  UdpTransportOptions negative;
  negative.receive_buffer_bytes = -1;
  EXPECT_THROW(UdpTransport{negative}, TransportError);

  // A small buffer that nobody reads while 100 datagrams arrive: the kernel drops the ones that
  // do not fit, and the next datagram's sequence number shows how many (fewer than 128: the
  // 8-bit sequence cannot tell a longer gap from a reordered datagram).
  constexpr int kSent = 100;
  UdpTransportOptions tiny;
  tiny.receive_buffer_bytes = 4096;
  UdpTransport receiver(tiny);
  RawSender raw;
  const CanFrame f = CanFrame::make(0x42, std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8});
  for (int seq = 0; seq < kSent; ++seq) {
    raw.send(receiver.local_port(), encode_cannelloni(std::span<const CanFrame>(&f, 1), static_cast<std::uint8_t>(seq)));
  }
  int kept = 0;
  while (receiver.receive(milliseconds(0)).ok()) ++kept;
  ASSERT_GT(kept, 0);
  ASSERT_LT(kept, kSent) << "a 4 KiB buffer held every datagram: nothing to test";
  raw.send(receiver.local_port(), encode_cannelloni(std::span<const CanFrame>(&f, 1), kSent));
  ASSERT_TRUE(receiver.receive(kReceiveTimeout).ok());
  EXPECT_EQ(receiver.stats().lost, static_cast<std::uint64_t>(kSent - kept));
}

TEST(UdpTransport, TimesOutWithoutTraffic) {
  UdpTransport receiver(UdpTransportOptions{});
  EXPECT_EQ(receiver.receive(milliseconds(0)).status, ReceiveStatus::kTimeout);
}

TEST(UdpTransport, NamesTheBadEndpoint) {
  try {
    UdpTransport t(UdpTransportOptions{"not-an-ip", 0, "", 0});
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()), "udp: bind host 'not-an-ip' is not an IPv4 address");
  }
  UdpTransport no_remote(UdpTransportOptions{});
  EXPECT_THROW(no_remote.send(CanFrame::make(1, {})), TransportError);
  no_remote.close();
  EXPECT_EQ(no_remote.receive(milliseconds(0)).status, ReceiveStatus::kClosed);
}

TEST(UdpTransport, ReportsAPortInUse) {
  UdpTransport first(UdpTransportOptions{});
  try {
    UdpTransport second(UdpTransportOptions{"127.0.0.1", first.local_port(), "", 0});
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()),
              "udp: cannot bind 127.0.0.1:" + std::to_string(first.local_port()) + ": Address already in use");
  }
}

}  // namespace
}  // namespace ddc::can
