// CsvLog (append, flush per line, no overwrite, write errors), atomic whole-file writes, read_csv.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "ddc/dataset_recorder/files.hpp"
#include "recorder_test_util.hpp"

namespace ddc::dataset_recorder {
namespace {

using test::file_text;
using test::ScratchDir;

TEST(CsvLog, EveryAppendIsInTheFileBeforeTheNextCall) {
  ScratchDir dir("csvlog_flush");
  CsvLog log(dir / "a.csv", "x,y");
  EXPECT_EQ(file_text(dir / "a.csv"), "x,y\n");
  log.append("1,2");
  EXPECT_EQ(file_text(dir / "a.csv"), "x,y\n1,2\n") << "the line is not flushed by append()";
  log.append("3,4");
  EXPECT_EQ(file_text(dir / "a.csv"), "x,y\n1,2\n3,4\n");
  EXPECT_EQ(log.lines(), 2u);
  EXPECT_EQ(log.bytes(), std::filesystem::file_size(dir / "a.csv"));
  log.close();
  EXPECT_THROW(log.append("5,6"), RecorderError);
}

TEST(CsvLog, NeverOverwritesAnExistingFile) {
  ScratchDir dir("csvlog_exists");
  { std::ofstream(dir / "a.csv") << "precious\n"; }
  try {
    CsvLog log(dir / "a.csv", "x");
    ADD_FAILURE() << "an existing file was opened";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find(dir / "a.csv"), std::string::npos) << e.what();
  }
  EXPECT_EQ(file_text(dir / "a.csv"), "precious\n");
}

TEST(CsvLog, ReportsACreateErrorWithThePath) {
  const std::string path = "/nonexistent_ddc_dir/a.csv";
  try {
    CsvLog log(path, "x");
    ADD_FAILURE() << "created a file in a missing directory";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(CsvLog, AFailedWriteThrowsNamingThePathAndLeavesAtMostATornLastLine) {
  ScratchDir dir("csvlog_full");
  const std::string path = dir / "a.csv";
  CsvLog log(path, "index,text");
  std::string error;
  {
    test::FileSizeLimit limit(1000);
    for (int i = 0; i < 1000 && error.empty(); ++i) {
      try {
        log.append(std::to_string(i) + ",some text to fill the file");
      } catch (const RecorderError& e) {
        error = e.what();
      }
    }
  }
  ASSERT_FALSE(error.empty()) << "no write error past the file size limit";
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("write failed"), std::string::npos) << error;
  const CsvTable table = read_csv(path);
  EXPECT_EQ(table.rows.size(), log.lines());
  EXPECT_LE(std::filesystem::file_size(path), 1000u);
}

TEST(CsvLog, RefusesALineWithALineBreak) {
  ScratchDir dir("csvlog_newline");
  CsvLog log(dir / "a.csv", "x");
  EXPECT_THROW(log.append("1\n2"), RecorderError);
  EXPECT_EQ(file_text(dir / "a.csv"), "x\n");
}

TEST(WriteFileAtomically, ReplacesTheWholeFileAndLeavesNoTemporary) {
  ScratchDir dir("atomic");
  write_file_atomically(dir / "m.yaml", "first: 1\n");
  write_file_atomically(dir / "m.yaml", "second: 2\n");
  EXPECT_EQ(file_text(dir / "m.yaml"), "second: 2\n");
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1) << "a temporary file was left behind";
}

TEST(WriteFileAtomically, FailsNamingThePath) {
  const std::string path = "/nonexistent_ddc_dir/m.yaml";
  try {
    write_file_atomically(path, "x");
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(ReadCsv, DropsOnlyATornLastLine) {
  ScratchDir dir("readcsv_torn");
  { std::ofstream(dir / "a.csv") << "a,b\n1,2\n3,4\n5,"; }
  const CsvTable table = read_csv(dir / "a.csv");
  EXPECT_TRUE(table.torn_last_line);
  ASSERT_EQ(table.rows.size(), 2u);
  EXPECT_EQ(table.rows[1], (std::vector<std::string>{"3", "4"}));
}

TEST(ReadCsv, RejectsACompleteRowWithTheWrongFieldCountNamingTheLine) {
  ScratchDir dir("readcsv_bad");
  { std::ofstream(dir / "a.csv") << "a,b\n1,2\n3\n5,6\n"; }
  try {
    read_csv(dir / "a.csv");
    ADD_FAILURE() << "a row with one field was accepted";
  } catch (const RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find(dir / "a.csv" + ":3:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ddc::dataset_recorder
