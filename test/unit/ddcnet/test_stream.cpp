// The stream CSV: writer/reader round trip and the reader's errors (path:line).

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <limits>

#include "ddc/ddcnet/stream.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

using test::TempDir;
using test::write_text;

constexpr const char* kHeader =
    "time_s,velocity_kmh,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_deg,target_"
    "kmh\n";

std::string read_error(const std::string& path, std::size_t min_rows = 0) {
  try {
    read_stream_csv(path, min_rows);
  } catch (const StreamError& e) {
    return e.what();
  }
  return "no error";
}

TEST(StreamCsv, WriterOutputReadsBackBitForBit) {
  TempDir dir;
  const std::string path = dir.file("stream.csv");
  const std::vector<StreamRow> rows = test::synthetic_stream(40, 3);
  test::write_stream(path, rows);
  const std::vector<StreamRow> back = read_stream_csv(path);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].time_s, rows[i].time_s) << i;
    EXPECT_EQ(back[i].velocity_kmh, rows[i].velocity_kmh) << i;
    EXPECT_EQ(back[i].acceleration_mps2, rows[i].acceleration_mps2) << i;
    EXPECT_EQ(back[i].joint_angle_deg, rows[i].joint_angle_deg) << i;
    EXPECT_EQ(back[i].joint_velocity_dps, rows[i].joint_velocity_dps) << i;
    EXPECT_EQ(back[i].command_deg, rows[i].command_deg) << i;
    EXPECT_EQ(back[i].target_kmh, rows[i].target_kmh) << i;
  }
}

TEST(StreamCsv, WriterFlushesEveryRowSoAReaderSeesItAtOnce) {
  TempDir dir;
  const std::string path = dir.file("live.csv");
  StreamCsvWriter writer(path);
  EXPECT_TRUE(read_stream_csv(path).empty());
  writer.append({0.0, 1.5, 0.0, 10.0, 0.0, 12.0, 5.0});
  writer.append({0.2, 1.75, 0.3, 11.0, 5.0, 12.5, 5.0});
  const std::vector<StreamRow> rows = read_stream_csv(path);  // writer still open
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].velocity_kmh, 1.75);
  EXPECT_EQ(rows[1].command_deg, 12.5);
}

TEST(StreamCsv, AWriteErrorSaysWhy) {
  // /dev/full fails every write with ENOSPC: the error names the file and the reason.
  try {
    StreamCsvWriter writer("/dev/full");
    FAIL() << "wrote a header to /dev/full";
  } catch (const StreamError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full:1: cannot write header: No space left on device"),
              std::string::npos) << e.what();
  }
  // A row past the file size limit fails with EFBIG (SIGXFSZ ignored), as a full disk with ENOSPC.
  TempDir dir;
  const std::string path = dir.file("limited.csv");
  StreamCsvWriter writer(path);
  std::string error;
  {
    const auto previous_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit previous{};
    getrlimit(RLIMIT_FSIZE, &previous);
    rlimit limit = previous;
    limit.rlim_cur = 400;
    setrlimit(RLIMIT_FSIZE, &limit);
    for (int i = 0; i < 100 && error.empty(); ++i) {
      try {
        writer.append({0.2 * i, 1.5, 0.0, 10.0, 0.0, 12.0, 5.0});
      } catch (const StreamError& e) {
        error = e.what();
      }
    }
    setrlimit(RLIMIT_FSIZE, &previous);
    std::signal(SIGXFSZ, previous_handler);
  }
  EXPECT_NE(error.find("limited.csv:"), std::string::npos) << error;
  EXPECT_NE(error.find("write error: File too large"), std::string::npos) << error;
}

TEST(StreamCsv, WriterRejectsNonFiniteValue) {
  TempDir dir;
  StreamCsvWriter writer(dir.file("w.csv"));
  StreamRow row;
  row.command_deg = std::numeric_limits<double>::quiet_NaN();
  try {
    writer.append(row);
    FAIL() << "no error";
  } catch (const StreamError& e) {
    EXPECT_NE(std::string(e.what()).find("w.csv:2: command_deg"), std::string::npos) << e.what();
  }
}

TEST(StreamCsv, AcceptsCrlfLineEndings) {
  TempDir dir;
  const std::string path = dir.file("crlf.csv");
  std::string header = kHeader;
  header.insert(header.size() - 1, "\r");
  write_text(path, header + "0,1,2,3,4,5,6\r\n0.2,1,2,3,4,5,6\r\n");
  const auto rows = read_stream_csv(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].target_kmh, 6.0);
}

TEST(StreamCsv, RejectsHeaderMissingAColumnAndNamesIt) {
  TempDir dir;
  const std::string path = dir.file("missing.csv");
  write_text(path,
             "time_s,velocity_kmh,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_"
             "deg\n0,1,2,3,4,5\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":1: header is missing column 'target_kmh'"), std::string::npos)
      << error;
}

TEST(StreamCsv, RejectsColumnsInAnotherOrder) {
  TempDir dir;
  const std::string path = dir.file("order.csv");
  write_text(path,
             "velocity_kmh,time_s,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_deg,"
             "target_kmh\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":1: header"), std::string::npos) << error;
  EXPECT_NE(error.find("not exactly"), std::string::npos) << error;
}

TEST(StreamCsv, RejectsNanAndNamesPathLineAndColumn) {
  TempDir dir;
  const std::string path = dir.file("nan.csv");
  write_text(path, std::string(kHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3,4,5,6\n0.4,nan,2,3,4,5,6\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":4: velocity_kmh = 'nan': must be finite"), std::string::npos)
      << error;
}

TEST(StreamCsv, RejectsInfinity) {
  TempDir dir;
  const std::string path = dir.file("inf.csv");
  write_text(path, std::string(kHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3,4,-inf,6\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":3: command_deg = '-inf': must be finite"), std::string::npos)
      << error;
}

TEST(StreamCsv, RejectsTextThatIsNotANumber) {
  TempDir dir;
  const std::string path = dir.file("text.csv");
  write_text(path, std::string(kHeader) + "0,1,2,3,4,5,6x\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":2: target_kmh = '6x': not a number"), std::string::npos) << error;
}

TEST(StreamCsv, RejectsRowWithWrongFieldCount) {
  TempDir dir;
  const std::string path = dir.file("fields.csv");
  write_text(path, std::string(kHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":3: row has 4 fields, expected 7"), std::string::npos) << error;
}

TEST(StreamCsv, RejectsTimeThatDoesNotIncrease) {
  TempDir dir;
  const std::string path = dir.file("time.csv");
  write_text(path, std::string(kHeader) + "0,1,2,3,4,5,6\n0.2,1,2,3,4,5,6\n0.2,1,2,3,4,5,6\n");
  const std::string error = read_error(path);
  EXPECT_NE(error.find(path + ":4: time_s = 0.2: must be greater"), std::string::npos) << error;
}

TEST(StreamCsv, RejectsTooFewRowsForOneWindow) {
  TempDir dir;
  const std::string path = dir.file("short.csv");
  test::write_stream(path, test::synthetic_stream(12, 1));
  const std::string error = read_error(path, 31);
  EXPECT_NE(error.find(path + ":13: only 12 data rows, need at least 31"), std::string::npos)
      << error;
}

TEST(StreamCsv, RejectsEmptyAndMissingFiles) {
  TempDir dir;
  const std::string empty = dir.file("empty.csv");
  write_text(empty, "");
  EXPECT_NE(read_error(empty).find(empty + ":1: empty file"), std::string::npos)
      << read_error(empty);
  const std::string missing = dir.file("nope.csv");
  EXPECT_NE(read_error(missing).find(missing + ": cannot open"), std::string::npos)
      << read_error(missing);
}

}  // namespace
}  // namespace ddc::ddcnet
