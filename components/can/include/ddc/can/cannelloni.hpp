#pragma once
/// @file cannelloni.hpp
/// @brief The cannelloni UDP wire format, version 2 (github.com/mguentner/cannelloni).
///
/// Datagram: version (1 byte, = 2), op code (1, DATA = 0), sequence number (1), frame count
/// (2, big-endian); then per frame: can_id (4, big-endian, with the Linux EFF 0x80000000,
/// RTR 0x40000000 and ERR 0x20000000 flags), len (1; bit 7 set = CAN FD), for FD one flags
/// byte (BRS 0x01, ESI 0x02), then len bytes of data (none for RTR frames).

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "ddc/can/can_frame.hpp"

namespace ddc::can {

/// A datagram that is not a well-formed cannelloni DATA packet (says which byte and why).
class CannelloniError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::uint8_t kCannelloniVersion = 2;
inline constexpr std::uint8_t kCannelloniOpData = 0;
inline constexpr std::size_t kCannelloniHeaderSize = 5;

struct CannelloniPacket {
  std::uint8_t sequence = 0;
  std::vector<CanFrame> frames;
};

/// Serializes frames into one DATA datagram (frames are validated; throws FrameError).
std::vector<std::uint8_t> encode_cannelloni(std::span<const CanFrame> frames, std::uint8_t sequence);
/// Parses one datagram. Throws CannelloniError for a wrong version/op code, a truncated frame,
/// an invalid length or trailing bytes; never reads outside `datagram`.
CannelloniPacket decode_cannelloni(std::span<const std::uint8_t> datagram);

}  // namespace ddc::can
