#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace ddc::can::cli {
namespace {

const std::string kComsDbc = std::string(DDC_CONFIG_DIR) + "/coms.dbc";
const std::string kComsChecks = std::string(DDC_CONFIG_DIR) + "/coms_checks.yaml";

struct Result {
  int code;
  std::string out, err;
};

Result run_cli(std::vector<std::string> args) {
  std::ostringstream out, err;
  const int code = run(args, out, err);
  return {code, out.str(), err.str()};
}

// A file in the test's temporary directory, removed afterwards.
class TempFile {
 public:
  TempFile(const std::string& text, const std::string& suffix)
      : path_(std::filesystem::temp_directory_path() /
              ("ddc_can_cli_" + std::to_string(::getpid()) + "_" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name() + suffix)) {
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::filesystem::remove(path_); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

TEST(DdcCanCli, DumpListsMessagesAndSignalLayout) {
  const Result r = run_cli({"dump", "--dbc", kComsDbc});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("COMS_WHEEL_SPEED  id 0x1A0  4 bytes  from COMS_ECU  cycle 20 ms\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  WHEEL_SPEED  start 7  16 bits  Motorola (bytes 0-1) unsigned  factor 0.01  offset 0  "
                       "[0, 655.35]  km/h\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("  MOTOR_TORQUE  start 7  16 bits  Motorola (bytes 0-1) signed  factor 0.01"), std::string::npos);
}

TEST(DdcCanCli, DecodesALogOneLinePerFrameWithStatuses) {
  // 04D2 = 12.34 km/h, counter 5, checksum 0x83 (see test_dbc_codec); then the same frame again
  // (repeated counter), a corrupted checksum, and an id the database does not know.
  const TempFile log("(1700000000.000000) can0 1A0#04D20583\n"
                    "(1700000000.020000) can0 1A0#04D20583\n"
                    "(1700000000.040000) can0 1A0#04D20600\n"
                    "(1700000000.060000) can0 7FF#01\n",
                    ".log");
  const Result r = run_cli({"decode", "--dbc", kComsDbc, "--checks", kComsChecks, log.path()});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_EQ(r.out,
            "(1700000000.000000) can0 1A0 COMS_WHEEL_SPEED ok WHEEL_SPEED=12.34 km/h, WHEEL_SPEED_STATUS=0 VALID, "
            "WHEEL_SPEED_COUNTER=5, WHEEL_SPEED_CHECKSUM=131\n"
            "(1700000000.020000) can0 1A0 COMS_WHEEL_SPEED counter_repeated WHEEL_SPEED=12.34 km/h, "
            "WHEEL_SPEED_STATUS=0 VALID, WHEEL_SPEED_COUNTER=5, WHEEL_SPEED_CHECKSUM=131\n"
            "(1700000000.040000) can0 1A0 COMS_WHEEL_SPEED checksum_mismatch WHEEL_SPEED=12.34 km/h, "
            "WHEEL_SPEED_STATUS=0 VALID, WHEEL_SPEED_COUNTER=6, WHEEL_SPEED_CHECKSUM=0\n"
            "(1700000000.060000) can0 7FF <unknown> unknown_message\n");
}

TEST(DdcCanCli, ErrorsNameFileAndLineAndExitNonZero) {
  const TempFile log("(1.000000) can0 1A0#04D20583\n(2.0) can0 1A0#XYZ\n", ".log");
  const Result bad_log = run_cli({"decode", "--dbc", kComsDbc, log.path()});
  EXPECT_EQ(bad_log.code, kExitError);
  EXPECT_EQ(bad_log.err, "ddc_can decode: " + log.path() + ":2: data 'XYZ' is not hexadecimal\n");

  const TempFile dbc("BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@3+ (1,0) [0|0] \"\" A\n", ".dbc");
  const Result bad_dbc = run_cli({"dump", "--strict", "--dbc", dbc.path()});
  EXPECT_EQ(bad_dbc.code, kExitError);
  EXPECT_EQ(bad_dbc.err,
            "ddc_can dump: " + dbc.path() + ":3: SG_ S: expected byte order 0 (Motorola) or 1 (Intel), got '3'\n");

  EXPECT_EQ(run_cli({"dump"}).code, kExitUsage);
  EXPECT_EQ(run_cli({"frob"}).code, kExitUsage);
  EXPECT_EQ(run_cli({"listen", "--dbc", kComsDbc, "--transport", "carrier-pigeon", "--port", "1"}).code, kExitUsage);
}

// One signal with a bad byte order, one message id above 0x7FF without the extended flag.
constexpr const char* kQuirkyDbc =
    "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@3+ (1,0) [0|0] \"\" A\n SG_ T : 8|8@1+ (1,0) [0|0] \"\" A\n"
    "BO_ 4096 E: 8 A\n SG_ U : 0|8@1+ (1,0) [0|0] \"\" A\n";

TEST(DdcCanCli, DumpPrintsTheWarningsAndASummaryAndExitsZero) {
  const TempFile dbc(kQuirkyDbc, ".dbc");
  const Result r = run_cli({"dump", "--dbc", dbc.path()});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_EQ(r.err, "warning: " + dbc.path() +
                       ":3: SG_ S: expected byte order 0 (Motorola) or 1 (Intel), got '3'; skipped line 3, signal "
                       "dropped\n"
                       "warning: " + dbc.path() +
                       ":5: BO_ E: id 4096 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000); read "
                       "as extended id 0x1000 (as if written 2147487744)\n");
  EXPECT_NE(r.out.find("E  id 0x1000 (extended)  8 bytes  from A\n"), std::string::npos) << r.out;
  const std::string summary =
      dbc.path() + ": 2 messages, 2 signals, 2 warnings (1 extended-id, 1 syntax; dropped 0 messages, 1 signals)\n";
  ASSERT_GE(r.out.size(), summary.size());
  EXPECT_EQ(r.out.substr(r.out.size() - summary.size()), summary);  // the last line
}

TEST(DdcCanCli, DumpSummarisesAFileWithoutWarnings) {
  const Result r = run_cli({"dump", "--dbc", kComsDbc});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const std::string last_line = r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1);
  EXPECT_EQ(last_line.rfind(kComsDbc + ": ", 0), 0U) << last_line;
  EXPECT_NE(last_line.find(" signals, 0 warnings\n"), std::string::npos) << last_line;
}

TEST(DdcCanCli, LintExitsNonZeroOnAnyWarningAndListsEveryOne) {
  const TempFile quirky(kQuirkyDbc, ".dbc");
  const Result r = run_cli({"lint", kComsDbc, quirky.path()});
  EXPECT_EQ(r.code, kExitWarnings);
  EXPECT_NE(r.out.find(quirky.path() + ":3: SG_ S: expected byte order"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(quirky.path() + ":5: BO_ E: id 4096 exceeds the 11-bit range"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(quirky.path() + ": 2 messages, 2 signals, 2 warnings"), std::string::npos) << r.out;

  EXPECT_EQ(run_cli({"lint", kComsDbc}).code, kExitOk);
  EXPECT_EQ(run_cli({"lint"}).code, kExitUsage);
  const Result missing = run_cli({"lint", "/nonexistent/x.dbc"});
  EXPECT_EQ(missing.code, kExitError);
  EXPECT_EQ(missing.err, "ddc_can lint: /nonexistent/x.dbc: cannot open DBC file\n");
}

TEST(DdcCanCli, DecodeNotesTheWarningsOnStderr) {
  const TempFile quirky(kQuirkyDbc, ".dbc");
  const TempFile log("(1.000000) can0 00001000#01\n", ".log");
  const Result r = run_cli({"decode", "--dbc", quirky.path(), log.path()});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_EQ(r.err, "ddc_can: 2 warnings in " + quirky.path() + " (ddc_can lint " + quirky.path() + " lists them)\n");
  EXPECT_EQ(run_cli({"decode", "--strict", "--dbc", quirky.path(), log.path()}).code, kExitError);
}

TEST(DdcCanCli, ListenTimesOutWithExitCode) {
  const Result r = run_cli({"listen", "--dbc", kComsDbc, "--transport", "udp", "--port", "0", "--count", "1",
                            "--timeout", "0.05"});
  EXPECT_EQ(r.code, kExitTimeout);
  EXPECT_EQ(r.err, "ddc_can listen: timeout after 0.05 s: received 0 of 1 frames\n");
}

}  // namespace
}  // namespace ddc::can::cli
