#pragma once
/// @file can_frame.hpp
/// @brief One CAN 2.0 or CAN FD frame, independent of any transport or database.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

namespace ddc::can {

/// Thrown for a frame that cannot exist on a CAN bus (id out of range, bad length ...).
class FrameError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::uint32_t kStandardIdMax = 0x7FF;       ///< 11-bit identifier
inline constexpr std::uint32_t kExtendedIdMax = 0x1FFFFFFF;  ///< 29-bit identifier
inline constexpr std::size_t kClassicMaxLength = 8;          ///< CAN 2.0 payload [bytes]
inline constexpr std::size_t kFdMaxLength = 64;              ///< CAN FD payload [bytes]

/// Payload length [bytes] for a data length code: 0..8 → 0..8, 9..15 → 12,16,20,24,32,48,64
/// (CAN FD). For classic CAN, codes 9..15 mean 8 bytes; pass fd = false for that reading.
/// Throws FrameError for dlc > 15.
std::size_t dlc_to_length(std::uint8_t dlc, bool fd = true);

/// Data length code for a payload length. Throws FrameError if the length is not one a frame
/// can carry (classic: 0..8; FD: 0..8, 12, 16, 20, 24, 32, 48, 64).
std::uint8_t length_to_dlc(std::size_t length, bool fd);

/// True if a frame of this kind can carry exactly `length` bytes.
bool is_valid_length(std::size_t length, bool fd);

/// One frame as seen on the bus. Plain data; the factory `make` validates it.
struct CanFrame {
  std::uint32_t id = 0;        ///< 11-bit (standard) or 29-bit (extended) identifier, no flags
  bool extended = false;       ///< 29-bit identifier (IDE)
  bool rtr = false;            ///< remote transmission request (classic CAN only; no payload)
  bool error = false;          ///< error frame as reported by the controller (id = error class)
  bool fd = false;             ///< CAN FD frame (payload up to 64 bytes)
  bool bitrate_switch = false; ///< FD only: data phase at the higher bit rate (BRS)
  bool error_passive = false;  ///< FD only: transmitter is error passive (ESI)
  std::uint8_t length = 0;     ///< payload length [bytes]; for RTR frames the requested length
  std::array<std::uint8_t, kFdMaxLength> data{};  ///< payload; bytes past `length` are zero
  /// Reception or log time since the Unix epoch (or the transport's own epoch); 0 = unknown.
  std::chrono::nanoseconds timestamp{0};

  /// Builds a data frame and validates id and length. Throws FrameError naming the bad value.
  static CanFrame make(std::uint32_t id, std::span<const std::uint8_t> payload,
                       bool extended = false, bool fd = false);

  /// The payload as a span of `length` bytes (empty for RTR frames).
  std::span<const std::uint8_t> payload() const;
  /// Data length code for `length` (FD mapping when fd is set).
  std::uint8_t dlc() const;
  /// Throws FrameError if id, length or flags are inconsistent (e.g. RTR with FD).
  void validate() const;

  /// Same id, flags and payload; the timestamp is not compared.
  friend bool operator==(const CanFrame& a, const CanFrame& b);
};

/// "123", "12345678" (8 digits when extended): the id as candump prints it.
std::string format_id(const CanFrame& frame);

}  // namespace ddc::can
