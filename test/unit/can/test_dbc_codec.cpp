#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ddc/can/checks.hpp"
#include "ddc/can/dbc_codec.hpp"

namespace ddc::can {
namespace {

const std::string kConstructsPath = std::string(DDC_CAN_TEST_DATA_DIR) + "/constructs.dbc";
const std::string kComsDbc = std::string(DDC_CONFIG_DIR) + "/coms.dbc";
const std::string kComsChecks = std::string(DDC_CONFIG_DIR) + "/coms_checks.yaml";

CanFrame frame_of(std::uint32_t id, std::vector<std::uint8_t> bytes, bool extended = false) {
  return CanFrame::make(id, bytes, extended);
}

std::vector<std::uint8_t> bytes_of(const CanFrame& f) { return {f.payload().begin(), f.payload().end()}; }

// Reference bit walk straight from the DBC definition, one bit at a time: Intel bit i of the
// signal sits at frame bit start+i (LSB first); Motorola starts at the MSB and steps down
// through each byte, then to bit 7 of the next byte.
std::uint64_t reference_raw(const std::vector<std::uint8_t>& data, int start, int length, ByteOrder order) {
  std::uint64_t raw = 0;
  int pos = start;
  for (int i = 0; i < length; ++i) {
    const int bit = (data[static_cast<std::size_t>(pos / 8)] >> (pos % 8)) & 1;
    if (order == ByteOrder::kLittleEndian) {
      raw |= std::uint64_t(bit) << i;
      ++pos;
    } else {
      raw = (raw << 1) | std::uint64_t(bit);
      pos = pos % 8 == 0 ? pos + 15 : pos - 1;
    }
  }
  return raw;
}

Signal make_signal(int start, int length, ByteOrder order) {
  Signal s;
  s.name = "S";
  s.start_bit = start;
  s.length = length;
  s.byte_order = order;
  return s;
}

bool fits(int start, int length, ByteOrder order, int bytes) {
  if (order == ByteOrder::kLittleEndian) return start + length <= bytes * 8;
  const int msb_linear = (start / 8) * 8 + (7 - start % 8);
  return msb_linear + length <= bytes * 8;
}

TEST(RawValue, MatchesTheBitWalkAtEveryPositionAndLength) {
  std::mt19937_64 rng(42);
  std::vector<std::uint8_t> data(16);
  int checked = 0;
  for (ByteOrder order : {ByteOrder::kLittleEndian, ByteOrder::kBigEndian}) {
    for (int start = 0; start < 128; ++start) {
      for (int length = 1; length <= 64; ++length) {
        if (!fits(start, length, order, 16)) continue;
        for (auto& b : data) b = static_cast<std::uint8_t>(rng());
        const Signal s = make_signal(start, length, order);
        ASSERT_EQ(get_raw_value(data, s), reference_raw(data, start, length, order))
            << (order == ByteOrder::kBigEndian ? "Motorola" : "Intel") << " start " << start << " length " << length;
        // Writing a fresh value changes exactly those bits.
        const std::uint64_t value = rng() & (length == 64 ? ~0ULL : (1ULL << length) - 1);
        std::vector<std::uint8_t> written = data;
        set_raw_value(written, s, value);
        ASSERT_EQ(reference_raw(written, start, length, order), value);
        set_raw_value(written, s, reference_raw(data, start, length, order));
        ASSERT_EQ(written, data) << "set_raw_value touched bits outside the signal";
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(RawValue, RejectsASignalBeyondThePayload) {
  const std::vector<std::uint8_t> data(2);
  EXPECT_THROW(get_raw_value(data, make_signal(9, 8, ByteOrder::kLittleEndian)), CodecError);
  EXPECT_THROW(get_raw_value(data, make_signal(15, 9, ByteOrder::kBigEndian)), CodecError);
}

TEST(RawValue, SignExtends) {
  EXPECT_EQ(sign_extend(0xFFD, 12), -3);
  EXPECT_EQ(sign_extend(0x7FF, 12), 2047);
  EXPECT_EQ(sign_extend(0x800, 12), -2048);
  EXPECT_EQ(sign_extend(0xFFFFFFFFFFFFFFFFULL, 64), -1);
}

class ConstructsCodec : public ::testing::Test {
 protected:
  ConstructsCodec() : codec_(load_dbc(kConstructsPath)) {}
  DbcCodec codec_;
};

TEST_F(ConstructsCodec, DecodesIntelSignalsAtOddPositions) {
  // U5_AT_3 = 22 → 22 << 3 = 0xB0 in byte 0.
  // S12_AT_13 raw -3 = 0xFFD: bits 0..2 (101) → byte 1 bits 5..7 = 0xA0; bits 3..10 → byte 2 = 0xFF;
  //   bit 11 → byte 3 bit 0 = 0x01. Physical = -3 * 0.5 - 1 = -2.5 deg.
  // U7_AT_57 = 100 → byte 7 bits 1..7 = 100 << 1 = 0xC8.
  const DecodedFrame d = codec_.decode(frame_of(100, {0xB0, 0xA0, 0xFF, 0x01, 0, 0, 0, 0xC8}));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_EQ(d.message->name, "INTEL_ODD");
  EXPECT_DOUBLE_EQ(*d.get("U5_AT_3"), 22);
  EXPECT_DOUBLE_EQ(*d.get("S12_AT_13"), -2.5);
  EXPECT_DOUBLE_EQ(*d.get("U7_AT_57"), 100);
}

TEST_F(ConstructsCodec, DecodesMotorolaSignalsAtOddPositions) {
  // M11_AT_2 raw -5 = 0x7FB (11 bits): MSB at byte 0 bit 2 → byte 0 = 0b111 = 0x07, byte 1 = 0xFB.
  // M9_AT_44 = 60.5 km/h → raw (60.5 - 10) / 0.25 = 202 = 0b0_1100_1010: bits 8..4 (01100) in byte 5
  //   bits 4..0 = 0x0C, bits 3..0 (1010) in byte 6 bits 7..4 = 0xA0.
  const DecodedFrame d = codec_.decode(frame_of(200, {0x07, 0xFB, 0, 0, 0, 0x0C, 0xA0, 0}));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*d.get("M11_AT_2"), -5);
  EXPECT_DOUBLE_EQ(*d.get("M9_AT_44"), 60.5);
}

TEST_F(ConstructsCodec, DecodesOnlyTheSignalsOfTheActiveMultiplexorValue) {
  // MODE = 1 (bits 0..1); PRESSURE = 1234.5 kPa → raw 12345 = 0x3039, Intel in bytes 1..2.
  DecodedFrame d = codec_.decode(frame_of(0x400, {0x01, 0x39, 0x30, 0, 0, 0, 0, 0x55}, true));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*d.get("PRESSURE"), 1234.5);
  EXPECT_DOUBLE_EQ(*d.get("ALWAYS"), 0x55);
  EXPECT_FALSE(d.get("TEMPERATURE").has_value());
  EXPECT_FALSE(d.get("SUBMUX").has_value());
  // MODE = 0: TEMPERATURE = raw -10 (0xF6) - 40 = -50 degC.
  d = codec_.decode(frame_of(0x400, {0x00, 0xF6, 0, 0, 0, 0, 0, 0}, true));
  EXPECT_DOUBLE_EQ(*d.get("TEMPERATURE"), -50);
  EXPECT_FALSE(d.get("PRESSURE").has_value());
}

TEST_F(ConstructsCodec, DecodesFloatSignals) {
  // 1.5f = 0x3FC00000, little-endian in bytes 0..3; F32_SCALED = 1.5 * 2 + 1 = 4.
  const DecodedFrame d = codec_.decode(frame_of(300, {0x00, 0x00, 0xC0, 0x3F, 0x00, 0x00, 0xC0, 0x3F}));
  EXPECT_DOUBLE_EQ(*d.get("F32"), 1.5);
  EXPECT_DOUBLE_EQ(*d.get("F32_SCALED"), 4.0);
  const CanFrame f = codec_.encode("DOUBLE", {{"F64", -2.25e100}});
  EXPECT_DOUBLE_EQ(*codec_.decode(f).get("F64"), -2.25e100);
}

TEST_F(ConstructsCodec, EncodesToTheHandComputedBytes) {
  EXPECT_EQ(bytes_of(codec_.encode("INTEL_ODD", {{"U5_AT_3", 22}, {"S12_AT_13", -2.5}, {"U7_AT_57", 100}})),
            (std::vector<std::uint8_t>{0xB0, 0xA0, 0xFF, 0x01, 0, 0, 0, 0xC8}));
  EXPECT_EQ(bytes_of(codec_.encode("MOTOROLA_ODD", {{"M11_AT_2", -5}, {"M9_AT_44", 60.5}})),
            (std::vector<std::uint8_t>{0x07, 0xFB, 0, 0, 0, 0x0C, 0xA0, 0}));
  const CanFrame mux = codec_.encode("EXT_MUX", {{"MODE", 1}, {"PRESSURE", 1234.5}, {"ALWAYS", 0x55}});
  EXPECT_TRUE(mux.extended);
  EXPECT_EQ(mux.id, 0x400U);
  EXPECT_EQ(bytes_of(mux), (std::vector<std::uint8_t>{0x01, 0x39, 0x30, 0, 0, 0, 0, 0x55}));
}

TEST_F(ConstructsCodec, RejectsASignalOfAnotherMultiplexorValue) {
  try {
    codec_.encode("EXT_MUX", {{"MODE", 0}, {"TEMPERATURE", 20}, {"PRESSURE", 1}, {"ALWAYS", 0}});
    FAIL();
  } catch (const CodecError& e) {
    EXPECT_EQ(std::string(e.what()), "encode EXT_MUX: PRESSURE is present only when MODE = 1, not 0");
  }
}

TEST_F(ConstructsCodec, ReportsUnknownIdsLengthMismatchAndNonDataFrames) {
  EXPECT_EQ(codec_.decode(frame_of(0x7FF, {1, 2})).status, DecodeStatus::kUnknownMessage);
  EXPECT_EQ(codec_.decode(frame_of(0x400, {1, 2, 3, 4, 5, 6, 7, 8})).status, DecodeStatus::kUnknownMessage)
      << "standard id 0x400 is not the extended message 0x400";
  const DecodedFrame short_frame = codec_.decode(frame_of(100, {1, 2, 3}));
  EXPECT_EQ(short_frame.status, DecodeStatus::kLengthMismatch);
  EXPECT_TRUE(short_frame.values.empty());
  CanFrame rtr = frame_of(100, {});
  rtr.rtr = true;
  EXPECT_EQ(codec_.decode(rtr).status, DecodeStatus::kNotDataFrame);
}

class ComsCodec : public ::testing::Test {
 protected:
  ComsCodec() : codec_(load_dbc(kComsDbc), load_check_config(kComsChecks)) {}
  DbcCodec codec_;
};

TEST_F(ComsCodec, DatabaseDescribesTheSimulatedBus) {
  const DbcDatabase& db = codec_.database();
  const Message* speed = db.find_message("COMS_WHEEL_SPEED");
  ASSERT_NE(speed, nullptr);
  EXPECT_EQ(db.attribute(speed->attributes, "GenMsgCycleTime"), AttributeValue{std::int64_t{20}});  // 50 Hz
  const Signal* v = speed->find_signal("WHEEL_SPEED");
  EXPECT_DOUBLE_EQ(v->factor, 0.01);
  EXPECT_EQ(v->length, 16);
  EXPECT_FALSE(v->is_signed);
  EXPECT_EQ(speed->find_signal("WHEEL_SPEED_COUNTER")->length, 4);
  EXPECT_EQ(speed->find_signal("WHEEL_SPEED_CHECKSUM")->length, 8);
  EXPECT_TRUE(db.find_message("COMS_MOTOR")->find_signal("MOTOR_TORQUE")->is_signed);
  EXPECT_DOUBLE_EQ(db.find_message("COMS_ACCEL_PEDAL")->find_signal("ACCEL_PEDAL_POSITION")->factor, 0.1);
  EXPECT_NE(db.find_node("COMS_ECU"), nullptr);
  EXPECT_NE(db.find_node("DDC_ADAPTER"), nullptr);
  EXPECT_TRUE(db.warnings.empty());
}

TEST_F(ComsCodec, EncodesTheWheelSpeedFrameWithCounterAndChecksum) {
  // 12.34 km/h → raw 1234 = 0x04D2 (Motorola, bytes 0..1); status 0, counter 5 → byte 2 = 0x05.
  // sum8_xor: id 0x1A0 bytes 0xA0 + 0x01; 0x04 + 0xD2 + 0x05 + 0xA0 + 0x01 = 380 = 0x17C →
  // 0x7C XOR 0xFF = 0x83.
  const CanFrame f = codec_.encode("COMS_WHEEL_SPEED",
                                   {{"WHEEL_SPEED", 12.34}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_COUNTER", 5}});
  EXPECT_EQ(f.id, 0x1A0U);
  EXPECT_EQ(bytes_of(f), (std::vector<std::uint8_t>{0x04, 0xD2, 0x05, 0x83}));
  const DecodedFrame d = codec_.decode(f);
  EXPECT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*d.get("WHEEL_SPEED"), 12.34);
}

TEST_F(ComsCodec, RoundTripsEverySignalOverItsRange) {
  std::mt19937_64 rng(7);
  int frames = 0;
  for (const Message& m : codec_.database().messages) {
    for (int k = 0; k <= 200; ++k) {
      std::vector<SignalInput> inputs;
      std::vector<double> expected;
      for (const Signal& s : m.signals) {
        if (s.name.find("CHECKSUM") != std::string::npos || s.name.find("COUNTER") != std::string::npos) continue;
        // k = 0 and 200 hit both extremes; in between, uniform random raw values.
        const double steps = std::round((s.max - s.min) / s.factor);
        const double raw_step = k == 0 ? 0 : k == 200 ? steps : std::floor(std::uniform_real_distribution<>(0, steps + 1)(rng));
        const double value = s.min + std::min(raw_step, steps) * s.factor;
        inputs.push_back({s.name, value});
        expected.push_back(value);
      }
      const CanFrame f = codec_.encode(m.name, inputs);
      const DecodedFrame d = codec_.decode(f);
      ASSERT_EQ(d.status, DecodeStatus::kOk) << m.name << " frame " << k;
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        const Signal* s = m.find_signal(inputs[i].name);
        EXPECT_NEAR(*d.get(inputs[i].name), expected[i], s->factor * 1e-6) << m.name << "." << s->name;
      }
      for (const SignalValue& v : d.values) {
        if (v.signal->name.find("COUNTER") != std::string::npos) {
          EXPECT_DOUBLE_EQ(v.value, k % 16);
        }
      }
      ++frames;
    }
  }
  EXPECT_EQ(frames, 3 * 201);
}

TEST_F(ComsCodec, FillsARollingCounterThatWraps) {
  for (int i = 0; i < 20; ++i) {
    const DecodedFrame d = codec_.decode(codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 1}, {"WHEEL_SPEED_STATUS", 0}}));
    EXPECT_EQ(d.status, DecodeStatus::kOk) << "frame " << i;
    EXPECT_DOUBLE_EQ(*d.get("WHEEL_SPEED_COUNTER"), i % 16);
  }
}

TEST_F(ComsCodec, ReportsAChecksumMismatch) {
  CanFrame f = codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 12.34}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_COUNTER", 5}});
  f.data[1] ^= 0x01;  // one flipped bit in the speed
  const DecodedFrame d = codec_.decode(f);
  EXPECT_EQ(d.status, DecodeStatus::kChecksumMismatch);
  EXPECT_EQ(d.received_checksum, 0x83);
  EXPECT_EQ(d.expected_checksum, 0x82);
  EXPECT_DOUBLE_EQ(*d.get("WHEEL_SPEED"), 12.35);  // values are still there, flagged
}

TEST_F(ComsCodec, ReportsARepeatedCounter) {
  const CanFrame f = codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 3}, {"WHEEL_SPEED_STATUS", 0}});
  EXPECT_EQ(codec_.decode(f).status, DecodeStatus::kOk);
  EXPECT_EQ(codec_.decode(f).status, DecodeStatus::kCounterRepeated);
}

TEST_F(ComsCodec, ReportsACounterJumpWithTheNumberOfLostFrames) {
  auto frame = [&](int counter) {
    return codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 3}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_COUNTER", double(counter)}});
  };
  EXPECT_EQ(codec_.decode(frame(14)).status, DecodeStatus::kOk);
  EXPECT_EQ(codec_.decode(frame(15)).status, DecodeStatus::kOk);
  EXPECT_EQ(codec_.decode(frame(0)).status, DecodeStatus::kOk);  // wraps modulo 16
  const DecodedFrame d = codec_.decode(frame(3));
  EXPECT_EQ(d.status, DecodeStatus::kCounterJump);
  EXPECT_EQ(d.counter_gap, 2);
  EXPECT_EQ(codec_.decode(frame(4)).status, DecodeStatus::kOk);  // resynchronized
}

TEST_F(ComsCodec, ACorruptFrameDoesNotMoveTheCounter) {
  CanFrame bad = codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 3}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_COUNTER", 1}});
  EXPECT_EQ(codec_.decode(codec_.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 3}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_COUNTER", 0}})).status,
            DecodeStatus::kOk);
  bad.data[3] ^= 0xFF;
  EXPECT_EQ(codec_.decode(bad).status, DecodeStatus::kChecksumMismatch);
  bad.data[3] ^= 0xFF;
  EXPECT_EQ(codec_.decode(bad).status, DecodeStatus::kOk);
}

TEST_F(ComsCodec, ReportsALengthMismatch) {
  EXPECT_EQ(codec_.decode(frame_of(0x1A0, {0x04, 0xD2, 0x05})).status, DecodeStatus::kLengthMismatch);
}

TEST_F(ComsCodec, EncodesSignedTorque) {
  // -1.5 Nm → raw -150 = 0xFF6A (Motorola, bytes 0..1).
  const CanFrame f = codec_.encode("COMS_MOTOR", {{"MOTOR_TORQUE", -1.5}, {"MOTOR_TORQUE_DEMAND", 4.99}});
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(f.data[1], 0x6A);
  EXPECT_DOUBLE_EQ(*codec_.decode(f).get("MOTOR_TORQUE"), -1.5);
}

TEST_F(ComsCodec, EncodeErrorsNameTheMessageAndSignal) {
  auto message_of = [&](std::initializer_list<SignalInput> values, std::string_view msg = "COMS_WHEEL_SPEED") {
    try {
      codec_.encode(msg, values);
    } catch (const CodecError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message_of({{"WHEEL_SPEED", 700}, {"WHEEL_SPEED_STATUS", 0}}),
            "encode COMS_WHEEL_SPEED: WHEEL_SPEED = 700: outside [0, 655.35] km/h");
  EXPECT_EQ(message_of({{"WHEEL_SPEED", -0.01}, {"WHEEL_SPEED_STATUS", 0}}),
            "encode COMS_WHEEL_SPEED: WHEEL_SPEED = -0.01: outside [0, 655.35] km/h");
  EXPECT_EQ(message_of({{"WHEEL_SPEED", 1}}), "encode COMS_WHEEL_SPEED: missing value for signal WHEEL_SPEED_STATUS");
  EXPECT_EQ(message_of({{"WHEEL_SPEED", 1}, {"WHEEL_SPEED_STATUS", 0}, {"SPEED", 1}}),
            "encode COMS_WHEEL_SPEED: no signal 'SPEED'");
  EXPECT_EQ(message_of({{"WHEEL_SPEED", 1}, {"WHEEL_SPEED_STATUS", 0}, {"WHEEL_SPEED_CHECKSUM", 1}}),
            "encode COMS_WHEEL_SPEED: WHEEL_SPEED_CHECKSUM is a checksum; the codec computes it");
  EXPECT_EQ(message_of({{"WHEEL_SPEED", std::nan("")}, {"WHEEL_SPEED_STATUS", 0}}),
            "encode COMS_WHEEL_SPEED: WHEEL_SPEED = nan: not a finite number");
  EXPECT_EQ(message_of({}, "NOPE"), "encode: no message 'NOPE' in " + kComsDbc);
}

TEST(PhysicalToRaw, RejectsValuesThatDoNotFitTheBits) {
  Signal s = make_signal(0, 8, ByteOrder::kLittleEndian);  // no [min|max] range given
  s.is_signed = true;
  EXPECT_EQ(physical_to_raw(s, -128), 0x80U);
  EXPECT_THROW(physical_to_raw(s, 128), CodecError);
  s.is_signed = false;
  EXPECT_EQ(physical_to_raw(s, 255), 0xFFU);
  EXPECT_THROW(physical_to_raw(s, -1), CodecError);
  EXPECT_EQ(physical_to_raw(s, 2.4), 2U);  // round to nearest
  EXPECT_EQ(physical_to_raw(s, 2.6), 3U);
  s.length = 64;
  s.is_signed = true;
  EXPECT_EQ(physical_to_raw(s, -9223372036854775808.0), 0x8000000000000000ULL);
  EXPECT_THROW(physical_to_raw(s, 9223372036854775808.0), CodecError);  // 2^63
  s.length = 32;
  s.value_type = ValueType::kFloat32;
  EXPECT_EQ(physical_to_raw(s, 1.5), 0x3FC00000U);
  EXPECT_THROW(physical_to_raw(s, 1e39), CodecError);
}

TEST(ToyotaChecksum, MatchesOpendbcDefinition) {
  const DbcDatabase db = parse_dbc_string(
      "BU_: XXX\nBO_ 180 SPEED: 8 XXX\n"
      " SG_ CHECKSUM : 63|8@0+ (1,0) [0|255] \"\" XXX\n"
      " SG_ SPEED : 47|16@0+ (0.0062,0) [0|0] \"mph\" XXX\n",
      "toyota.dbc");
  DbcCodec codec(db, {CheckConfig{"SPEED", "", "CHECKSUM", ChecksumAlgorithm::kToyotaSum, "test"}});
  // SPEED raw 0x1234 in bytes 5..6. Checksum = (length 8 + id byte 0xB4 + 0x12 + 0x34) & 0xFF
  // = (8 + 180 + 18 + 52) & 0xFF = 258 & 0xFF = 0x02.
  const CanFrame f = codec.encode("SPEED", {{"SPEED", 0x1234 * 0.0062}});
  EXPECT_EQ(bytes_of(f), (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0x12, 0x34, 0x02}));
  EXPECT_EQ(codec.decode(f).status, DecodeStatus::kOk);
}

TEST(CheckConfig, LoadsTheComsChecks) {
  const std::vector<CheckConfig> checks = load_check_config(kComsChecks);
  ASSERT_EQ(checks.size(), 3U);
  EXPECT_EQ(checks[0].message, "COMS_WHEEL_SPEED");
  EXPECT_EQ(checks[0].counter_signal, "WHEEL_SPEED_COUNTER");
  EXPECT_EQ(checks[0].checksum, ChecksumAlgorithm::kSum8Xor);
  EXPECT_EQ(checks[0].origin, kComsChecks + ":7");
}

TEST(CheckConfig, RejectsUnknownKeysAndAlgorithmsWithLine) {
  auto error_of = [](const char* yaml) {
    try {
      parse_check_config(yaml, "c.yaml");
    } catch (const CheckConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("checks:\n  - message: A\n    counter: X\n"),
            "c.yaml:3: unknown key 'counter' (expected message, counter_signal, checksum_signal, checksum)");
  EXPECT_EQ(error_of("checks:\n  - message: A\n    checksum_signal: C\n    checksum: crc32\n"),
            "c.yaml:4: unknown checksum algorithm 'crc32' (expected none, sum8_xor or toyota_sum)");
  EXPECT_EQ(error_of("checks:\n  - counter_signal: X\n"), "c.yaml:2: check without 'message'");
  EXPECT_EQ(error_of("checks:\n  - message: A\n    checksum: sum8_xor\n"),
            "c.yaml:2: message A: 'checksum_signal' and 'checksum' must be given together");
}

TEST(CheckConfig, CodecRejectsChecksThatDoNotMatchTheDatabase) {
  DbcDatabase db = load_dbc(kComsDbc);
  auto error_of = [&](CheckConfig c) {
    try {
      DbcCodec codec(db, {c});
    } catch (const CheckConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of({"NOPE", "", "", ChecksumAlgorithm::kNone, "x.yaml:3"}), "x.yaml:3: no message 'NOPE' in " + kComsDbc);
  EXPECT_EQ(error_of({"COMS_WHEEL_SPEED", "NOPE", "", ChecksumAlgorithm::kNone, "x.yaml:3"}),
            "x.yaml:3: message COMS_WHEEL_SPEED has no counter signal 'NOPE'");
  EXPECT_EQ(error_of({"COMS_WHEEL_SPEED", "WHEEL_SPEED", "", ChecksumAlgorithm::kNone, "x.yaml:3"}),
            "x.yaml:3: counter COMS_WHEEL_SPEED.WHEEL_SPEED must be a plain integer of at most 8 bits");
  EXPECT_EQ(error_of({"COMS_WHEEL_SPEED", "", "WHEEL_SPEED_COUNTER", ChecksumAlgorithm::kSum8Xor, "x.yaml:3"}),
            "x.yaml:3: checksum COMS_WHEEL_SPEED.WHEEL_SPEED_COUNTER must be 8 bits on a byte boundary");
}

}  // namespace
}  // namespace ddc::can
