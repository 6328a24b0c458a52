// Real vehicles' databases from commaai/opendbc (in DDC_SHARED_DATA_DIR/dbc, outside the
// project): they must parse, and their speed signals must decode as the files define them.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ddc/can/dbc_codec.hpp"

namespace ddc::can {
namespace {

const std::string kDbcDir = std::string(DDC_SHARED_DATA_DIR) + "/dbc";

// Loads a shared database, or skips the test when the shared data folder is absent.
#define LOAD_SHARED_DBC_OR_SKIP(var, file)                                                  \
  const std::string var##_path = kDbcDir + "/" + (file);                                   \
  if (!std::filesystem::exists(var##_path)) {                                               \
    GTEST_SKIP() << "shared DBC data not found at " << var##_path << " (DDC_SHARED_DATA_DIR)"; \
  }                                                                                         \
  DbcCodec var(load_dbc(var##_path))

CanFrame frame_of(std::uint32_t id, std::vector<std::uint8_t> bytes) { return CanFrame::make(id, bytes); }

class RealDbc : public ::testing::TestWithParam<const char*> {};

TEST_P(RealDbc, ParsesWithoutError) {
  const std::string path = kDbcDir + "/" + GetParam();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared DBC data not found at " << path;
  const DbcDatabase db = load_dbc(path);
  EXPECT_GT(db.messages.size(), 20U);
  std::size_t signals = 0;
  for (const Message& m : db.messages) signals += m.signals.size();
  EXPECT_GT(signals, 70U);
}

// Every *.dbc of the shared folder, sorted; empty if the folder is absent.
std::vector<std::string> shared_dbc_files() {
  std::vector<std::string> files;
  if (!std::filesystem::is_directory(kDbcDir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(kDbcDir)) {
    if (entry.path().extension() == ".dbc") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Counted from the text alone, not by the parser: lines whose first word is BO_ or SG_,
// leaving out the pseudo message VECTOR__INDEPENDENT_SIG_MSG (signals on no frame) and its SG_s.
struct LineCounts {
  std::size_t messages = 0;
  std::size_t signals = 0;
};
LineCounts count_bo_sg_lines(const std::string& path) {
  LineCounts counts;
  std::ifstream in(path);
  std::string line;
  bool independent = false;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string first, id, name;
    words >> first;
    if (first == "BO_") {
      words >> id >> name;
      independent = name.rfind("VECTOR__INDEPENDENT_SIG_MSG", 0) == 0;
      if (!independent) ++counts.messages;
    } else if (first == "SG_" && !independent) {
      ++counts.signals;
    }
  }
  return counts;
}

std::size_t signal_count(const DbcDatabase& db) {
  std::size_t n = 0;
  for (const Message& m : db.messages) n += m.signals.size();
  return n;
}

constexpr std::size_t kSharedDbcFiles = 51;

TEST(RealDbcAll, EveryFileLoadsWithEveryBoAndSgLineReadOrReportedDropped) {
  const std::vector<std::string> files = shared_dbc_files();
  if (files.empty()) GTEST_SKIP() << "shared DBC data not found at " << kDbcDir << " (DDC_SHARED_DATA_DIR)";
  EXPECT_GE(files.size(), kSharedDbcFiles);
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    DbcDatabase db;
    ASSERT_NO_THROW(db = load_dbc(path));
    std::size_t dropped_messages = 0;
    std::size_t dropped_signals = 0;
    for (const DbcWarning& w : db.warnings) {
      EXPECT_EQ(w.text.rfind(path + ":" + std::to_string(w.line) + ": ", 0), 0U) << w.text;
      dropped_messages += w.dropped_messages;
      dropped_signals += w.dropped_signals;
    }
    const LineCounts lines = count_bo_sg_lines(path);
    EXPECT_GT(lines.messages, 0U);
    EXPECT_EQ(db.messages.size(), lines.messages - dropped_messages);
    EXPECT_EQ(signal_count(db), lines.signals - dropped_signals);
  }
}

TEST(RealDbcAll, StrictModeRefusesExactlyTheFilesWithQuirksAndReadsTheOthersTheSame) {
  const std::vector<std::string> files = shared_dbc_files();
  if (files.empty()) GTEST_SKIP() << "shared DBC data not found at " << kDbcDir << " (DDC_SHARED_DATA_DIR)";
  DbcParseOptions strict;
  strict.strict = true;
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    const DbcDatabase lenient = load_dbc(path);
    const auto first_quirk = std::find_if(lenient.warnings.begin(), lenient.warnings.end(), [](const DbcWarning& w) {
      return w.kind != DbcWarningKind::kUnresolvedReference;
    });
    if (first_quirk == lenient.warnings.end()) {
      const DbcDatabase db = load_dbc(path, strict);
      EXPECT_EQ(db.messages.size(), lenient.messages.size());
      EXPECT_EQ(signal_count(db), signal_count(lenient));
      EXPECT_EQ(db.warnings.size(), lenient.warnings.size());
      continue;
    }
    try {
      load_dbc(path, strict);
      ADD_FAILURE() << "strict mode accepted a file with quirk " << first_quirk->text;
    } catch (const DbcError& e) {
      // The error is one of the quirks (the lexer's come before the parser's).
      const std::string error = e.what();
      EXPECT_TRUE(std::any_of(lenient.warnings.begin(), lenient.warnings.end(), [&](const DbcWarning& w) {
        return w.kind != DbcWarningKind::kUnresolvedReference &&
               error.rfind(path + ":" + std::to_string(w.line) + ": ", 0) == 0;
      })) << error;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Opendbc, RealDbc,
                         ::testing::Values("toyota_prius_2010_pt.dbc", "toyota_iQ_2009_can.dbc", "vw_mqb.dbc",
                                           "tesla_can.dbc"));

TEST(RealDbcCounts, ReadsEveryMessageAndSignal) {
  // Counted with grep -c '^BO_ ' and '^ *SG_ ' on the files.
  struct Expected {
    const char* file;
    std::size_t messages, signals;
  };
  for (const Expected& e : {Expected{"toyota_prius_2010_pt.dbc", 26, 78}, Expected{"toyota_iQ_2009_can.dbc", 26, 72},
                            Expected{"vw_mqb.dbc", 113, 1348}, Expected{"tesla_can.dbc", 44, 572}}) {
    const std::string path = kDbcDir + "/" + e.file;
    if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared DBC data not found at " << path;
    const DbcDatabase db = load_dbc(path);
    std::size_t signals = 0;
    for (const Message& m : db.messages) signals += m.signals.size();
    EXPECT_EQ(db.messages.size(), e.messages) << e.file;
    EXPECT_EQ(signals, e.signals) << e.file;
  }
}

TEST(ToyotaIq, DecodesVehicleSpeed) {
  LOAD_SHARED_DBC_OR_SKIP(codec, "toyota_iQ_2009_can.dbc");
  // BO_ 180 VEHICLE_DYNAMICS, VEHICLE_SPEED : 47|16@0+ (0.01,0) "km/h": Motorola, MSB at byte 5
  // bit 7, so bytes 5..6 big-endian. 50.00 km/h → raw 5000 = 0x1388 → byte 5 = 0x13, byte 6 = 0x88.
  const DecodedFrame d = codec.decode(frame_of(180, {0, 0, 0, 0, 0, 0x13, 0x88, 0}));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_EQ(d.message->name, "VEHICLE_DYNAMICS");
  EXPECT_DOUBLE_EQ(*d.get("VEHICLE_SPEED"), 50.0);
}

TEST(ToyotaPrius, DecodesSpeedAndChecksAToyotaChecksum) {
  const std::string path = kDbcDir + "/toyota_prius_2010_pt.dbc";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared DBC data not found at " << path;
  DbcCodec codec(load_dbc(path), {CheckConfig{"SPEED", "", "CHECKSUM", ChecksumAlgorithm::kToyotaSum, "test"}});
  // BO_ 180 SPEED, SPEED : 47|16@0+ (0.0062,0) "mph" → bytes 5..6 big-endian.
  // raw 0x0FA0 = 4000 → 4000 * 0.0062 = 24.8 mph.
  // CHECKSUM : 63|8@0+ is byte 7 = (length 8 + id 0xB4 + 0x0F + 0xA0) & 0xFF = 363 & 0xFF = 0x6B.
  const DecodedFrame d = codec.decode(frame_of(180, {0, 0, 0, 0, 0, 0x0F, 0xA0, 0x6B}));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_NEAR(*d.get("SPEED"), 24.8, 1e-9);
  EXPECT_EQ(codec.decode(frame_of(180, {0, 0, 0, 0, 0, 0x0F, 0xA1, 0x6B})).status, DecodeStatus::kChecksumMismatch);
}

TEST(VwMqb, DecodesEspVehicleSpeedAndMultiplexedVin) {
  LOAD_SHARED_DBC_OR_SKIP(codec, "vw_mqb.dbc");
  // BO_ 253 ESP_21, ESP_v_Signal : 32|16@1+ (0.01,0) "Unit_KiloMeterPerHour": Intel, bytes 4..5
  // little-endian. 100.00 km/h → raw 10000 = 0x2710 → byte 4 = 0x10, byte 5 = 0x27.
  const DecodedFrame d = codec.decode(frame_of(253, {0, 0, 0, 0, 0x10, 0x27, 0, 0}));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*d.get("ESP_v_Signal"), 100.0);
  // BO_ 1716 VIN_01: VIN_01_MUX M : 0|2@1+; VIN_4 m1 : 8|8@1+; KS_Geheimnis_1 m0 : 8|8@1+.
  // Mux 1 and byte 1 = 'W' (0x57): VIN_4 = 87, the m0 signal absent.
  const DecodedFrame vin = codec.decode(frame_of(1716, {0x01, 0x57, 0, 0, 0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(*vin.get("VIN_4"), 87);
  EXPECT_FALSE(vin.get("KS_Geheimnis_1").has_value());
  EXPECT_DOUBLE_EQ(*vin.get("VIN_01_MUX"), 1);
}

TEST(Tesla, DecodesVehicleSpeedsAndSignedTorque) {
  LOAD_SHARED_DBC_OR_SKIP(codec, "tesla_can.dbc");
  // BO_ 341 ESP_B, ESP_vehicleSpeed : 47|16@0+ (0.00999999978,0) "kph": bytes 5..6 big-endian.
  // raw 8888 = 0x22B8 → 8888 * 0.00999999978 = 88.87999804 kph.
  const DecodedFrame esp = codec.decode(frame_of(341, {0, 0, 0, 0, 0, 0x22, 0xB8, 0}));
  ASSERT_EQ(esp.status, DecodeStatus::kOk);
  EXPECT_NEAR(*esp.get("ESP_vehicleSpeed"), 88.88, 1e-5);
  // BO_ 280 DI_torque2 (6 bytes): DI_torqueEstimate : 0|12@1- (0.5,0) "Nm", DI_vehicleSpeed :
  // 16|12@1+ (0.05,-25) "MPH". Torque -100 Nm → raw -200 = 0xF38 (12-bit two's complement) →
  // byte 0 = 0x38, byte 1 low nibble = 0xF. Speed 30 MPH → raw (30 + 25) / 0.05 = 1100 = 0x44C →
  // byte 2 = 0x4C, byte 3 low nibble = 0x4.
  const DecodedFrame di = codec.decode(frame_of(280, {0x38, 0x0F, 0x4C, 0x04, 0, 0}));
  ASSERT_EQ(di.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*di.get("DI_torqueEstimate"), -100.0);
  EXPECT_NEAR(*di.get("DI_vehicleSpeed"), 30.0, 1e-9);
}

TEST(RealDbcRoundTrip, EncodesAndDecodesTeslaTorqueFrame) {
  LOAD_SHARED_DBC_OR_SKIP(codec, "tesla_can.dbc");
  const Message* m = codec.database().find_message("DI_torque2");
  ASSERT_NE(m, nullptr);
  std::vector<SignalInput> inputs;
  for (const Signal& s : m->signals) inputs.push_back({s.name, s.name == "DI_torqueEstimate" ? -100.0 : s.min});
  const CanFrame f = codec.encode("DI_torque2", inputs);
  EXPECT_DOUBLE_EQ(*codec.decode(f).get("DI_torqueEstimate"), -100.0);
}

}  // namespace
}  // namespace ddc::can
