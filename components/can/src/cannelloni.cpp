#include "ddc/can/cannelloni.hpp"

#include <algorithm>
#include <string>

namespace ddc::can {
namespace {

// Linux <linux/can.h> flag bits, repeated here so the format needs no Linux headers.
constexpr std::uint32_t kEffFlag = 0x80000000U;
constexpr std::uint32_t kRtrFlag = 0x40000000U;
constexpr std::uint32_t kErrFlag = 0x20000000U;
constexpr std::uint8_t kFdLengthFlag = 0x80;
constexpr std::uint8_t kFdBrs = 0x01;
constexpr std::uint8_t kFdEsi = 0x02;

[[noreturn]] void fail(std::size_t offset, const std::string& what) {
  throw CannelloniError("cannelloni datagram, byte " + std::to_string(offset) + ": " + what);
}

}  // namespace

std::vector<std::uint8_t> encode_cannelloni(std::span<const CanFrame> frames, std::uint8_t sequence) {
  if (frames.size() > 0xFFFF) throw FrameError("cannelloni: more than 65535 frames in one datagram");
  std::vector<std::uint8_t> out;
  out.reserve(kCannelloniHeaderSize + frames.size() * (6 + kClassicMaxLength));
  out.push_back(kCannelloniVersion);
  out.push_back(kCannelloniOpData);
  out.push_back(sequence);
  out.push_back(static_cast<std::uint8_t>(frames.size() >> 8));
  out.push_back(static_cast<std::uint8_t>(frames.size() & 0xFF));
  for (const CanFrame& f : frames) {
    f.validate();
    std::uint32_t id = f.id;
    if (f.extended) id |= kEffFlag;
    if (f.rtr) id |= kRtrFlag;
    if (f.error) id |= kErrFlag;
    for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(id >> shift));
    out.push_back(static_cast<std::uint8_t>(f.length | (f.fd ? kFdLengthFlag : 0)));
    if (f.fd) {
      out.push_back(static_cast<std::uint8_t>((f.bitrate_switch ? kFdBrs : 0) | (f.error_passive ? kFdEsi : 0)));
    }
    if (!f.rtr) out.insert(out.end(), f.data.begin(), f.data.begin() + f.length);
  }
  return out;
}

CannelloniPacket decode_cannelloni(std::span<const std::uint8_t> d) {
  if (d.size() < kCannelloniHeaderSize) fail(d.size(), "shorter than the 5-byte header");
  if (d[0] != kCannelloniVersion) fail(0, "version " + std::to_string(d[0]) + ", expected 2");
  if (d[1] != kCannelloniOpData) fail(1, "op code " + std::to_string(d[1]) + " is not DATA (0)");
  CannelloniPacket packet;
  packet.sequence = d[2];
  const std::size_t count = (std::size_t{d[3]} << 8) | d[4];
  // Every frame takes at least 5 bytes: reject impossible counts before allocating.
  if (count > (d.size() - kCannelloniHeaderSize) / 5) {
    fail(3, "count " + std::to_string(count) + " exceeds what " + std::to_string(d.size()) + " bytes can hold");
  }
  packet.frames.reserve(count);
  std::size_t pos = kCannelloniHeaderSize;
  for (std::size_t i = 0; i < count; ++i) {
    if (d.size() - pos < 5) fail(pos, "frame " + std::to_string(i) + " header truncated");
    const std::uint32_t raw_id = (std::uint32_t{d[pos]} << 24) | (std::uint32_t{d[pos + 1]} << 16) |
                                 (std::uint32_t{d[pos + 2]} << 8) | std::uint32_t{d[pos + 3]};
    const std::uint8_t len_byte = d[pos + 4];
    pos += 5;
    CanFrame f;
    f.extended = (raw_id & kEffFlag) != 0;
    f.rtr = (raw_id & kRtrFlag) != 0;
    f.error = (raw_id & kErrFlag) != 0;
    f.id = raw_id & kExtendedIdMax;
    f.fd = (len_byte & kFdLengthFlag) != 0;
    f.length = static_cast<std::uint8_t>(len_byte & ~kFdLengthFlag);
    if (f.fd) {
      if (pos >= d.size()) fail(pos, "frame " + std::to_string(i) + " FD flags byte missing");
      f.bitrate_switch = (d[pos] & kFdBrs) != 0;
      f.error_passive = (d[pos] & kFdEsi) != 0;
      ++pos;
    }
    try {
      f.validate();
    } catch (const FrameError& e) {
      fail(pos, "frame " + std::to_string(i) + ": " + e.what());
    }
    if (!f.rtr) {
      if (d.size() - pos < f.length) fail(pos, "frame " + std::to_string(i) + " data truncated");
      std::copy_n(d.begin() + static_cast<std::ptrdiff_t>(pos), f.length, f.data.begin());
      pos += f.length;
    }
    packet.frames.push_back(f);
  }
  if (pos != d.size()) fail(pos, std::to_string(d.size() - pos) + " trailing bytes after the last frame");
  return packet;
}

}  // namespace ddc::can
