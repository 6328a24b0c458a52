#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "ddc/can/can_frame.hpp"

namespace ddc::can {
namespace {

TEST(CanFrame, MapsFdDataLengthCodesToLengths) {
  const std::array<std::size_t, 16> expected = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(dlc_to_length(dlc), expected[dlc]) << "dlc " << int{dlc};
    EXPECT_EQ(length_to_dlc(expected[dlc], true), dlc);
  }
}

TEST(CanFrame, ClassicCodesAboveEightMeanEightBytes) {
  EXPECT_EQ(dlc_to_length(9, false), 8U);
  EXPECT_EQ(dlc_to_length(15, false), 8U);
  EXPECT_THROW(dlc_to_length(16), FrameError);
}

TEST(CanFrame, RejectsLengthsNoFrameCarries) {
  EXPECT_THROW(length_to_dlc(9, true), FrameError);
  EXPECT_THROW(length_to_dlc(12, false), FrameError);
  EXPECT_TRUE(is_valid_length(48, true));
  EXPECT_FALSE(is_valid_length(65, true));
}

TEST(CanFrame, MakeValidatesIdRange) {
  const std::vector<std::uint8_t> payload = {1, 2, 3};
  EXPECT_NO_THROW(CanFrame::make(0x7FF, payload));
  try {
    CanFrame::make(0x800, payload);
    FAIL() << "11-bit id 0x800 accepted";
  } catch (const FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("0x800"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CanFrame::make(0x1FFFFFFF, payload, true));
  EXPECT_THROW(CanFrame::make(0x20000000, payload, true), FrameError);
}

TEST(CanFrame, FdFrameCarriesSixtyFourBytes) {
  std::vector<std::uint8_t> payload(64);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i);
  const CanFrame f = CanFrame::make(0x123, payload, false, true);
  EXPECT_EQ(f.length, 64);
  EXPECT_EQ(f.dlc(), 15);
  EXPECT_EQ(f.payload()[63], 63);
  EXPECT_THROW(CanFrame::make(0x123, std::vector<std::uint8_t>(9), false, false), FrameError);
  EXPECT_THROW(CanFrame::make(0x123, std::vector<std::uint8_t>(13), false, true), FrameError);
}

TEST(CanFrame, RejectsRtrOnFd) {
  CanFrame f;
  f.fd = true;
  f.rtr = true;
  EXPECT_THROW(f.validate(), FrameError);
}

TEST(CanFrame, EqualityIgnoresTimestampButNotPayload) {
  CanFrame a = CanFrame::make(0x10, std::vector<std::uint8_t>{1, 2});
  CanFrame b = a;
  b.timestamp = std::chrono::seconds(5);
  EXPECT_EQ(a, b);
  b.data[1] = 3;
  EXPECT_FALSE(a == b);
}

TEST(CanFrame, FormatsIdsAsCandumpDoes) {
  EXPECT_EQ(format_id(CanFrame::make(0x1A, {})), "01A");
  EXPECT_EQ(format_id(CanFrame::make(0x1A, {}, true)), "0000001A");
}

}  // namespace
}  // namespace ddc::can
