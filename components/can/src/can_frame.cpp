#include "ddc/can/can_frame.hpp"

#include <algorithm>
#include <cstdio>

namespace ddc::can {
namespace {

constexpr std::array<std::uint8_t, 16> kDlcToLength = {0,  1,  2,  3,  4,  5,  6,  7,
                                                       8, 12, 16, 20, 24, 32, 48, 64};

}  // namespace

std::size_t dlc_to_length(std::uint8_t dlc, bool fd) {
  if (dlc > 15) {
    throw FrameError("CAN DLC " + std::to_string(dlc) + " out of range 0..15");
  }
  if (!fd && dlc > 8) return 8;
  return kDlcToLength[dlc];
}

bool is_valid_length(std::size_t length, bool fd) {
  if (length <= kClassicMaxLength) return true;
  if (!fd) return false;
  return std::find(kDlcToLength.begin(), kDlcToLength.end(), length) != kDlcToLength.end();
}

std::uint8_t length_to_dlc(std::size_t length, bool fd) {
  if (!is_valid_length(length, fd)) {
    throw FrameError("CAN" + std::string(fd ? " FD" : "") + " frame cannot carry " +
                     std::to_string(length) + " bytes");
  }
  const auto it = std::find(kDlcToLength.begin(), kDlcToLength.end(), length);
  return static_cast<std::uint8_t>(it - kDlcToLength.begin());
}

CanFrame CanFrame::make(std::uint32_t id, std::span<const std::uint8_t> payload, bool extended,
                        bool fd) {
  CanFrame frame;
  frame.id = id;
  frame.extended = extended;
  frame.fd = fd;
  if (payload.size() > kFdMaxLength) {
    throw FrameError("CAN frame " + format_id(frame) + ": payload of " +
                     std::to_string(payload.size()) + " bytes exceeds 64");
  }
  frame.length = static_cast<std::uint8_t>(payload.size());
  std::copy(payload.begin(), payload.end(), frame.data.begin());
  frame.validate();
  return frame;
}

std::span<const std::uint8_t> CanFrame::payload() const {
  if (rtr) return {};
  return {data.data(), std::min<std::size_t>(length, kFdMaxLength)};
}

std::uint8_t CanFrame::dlc() const { return length_to_dlc(length, fd); }

void CanFrame::validate() const {
  const std::uint32_t max_id = extended || error ? kExtendedIdMax : kStandardIdMax;
  if (id > max_id) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%X", static_cast<unsigned>(id));
    throw FrameError(std::string("CAN id ") + buf + " exceeds the " +
                     (extended || error ? "29" : "11") + "-bit range");
  }
  if (!is_valid_length(length, fd)) {
    throw FrameError("CAN frame " + format_id(*this) + ": invalid length " +
                     std::to_string(length) + (fd ? " for CAN FD" : " for classic CAN"));
  }
  if (fd && rtr) throw FrameError("CAN frame " + format_id(*this) + ": CAN FD has no RTR frames");
  if (!fd && (bitrate_switch || error_passive)) {
    throw FrameError("CAN frame " + format_id(*this) + ": BRS/ESI flags need a CAN FD frame");
  }
}

bool operator==(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.rtr != b.rtr || a.error != b.error ||
      a.fd != b.fd || a.bitrate_switch != b.bitrate_switch ||
      a.error_passive != b.error_passive || a.length != b.length) {
    return false;
  }
  const auto pa = a.payload();
  const auto pb = b.payload();
  return std::equal(pa.begin(), pa.end(), pb.begin(), pb.end());
}

std::string format_id(const CanFrame& frame) {
  char buf[16];
  if (frame.extended || frame.error) {
    std::snprintf(buf, sizeof buf, "%08X", static_cast<unsigned>(frame.id));
  } else {
    std::snprintf(buf, sizeof buf, "%03X", static_cast<unsigned>(frame.id));
  }
  return buf;
}

}  // namespace ddc::can
