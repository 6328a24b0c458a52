// One-line node logs in the ROS 2 console format, with an injected clock.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/log.hpp"

namespace ddc::core {
namespace {

constexpr double kStamp_s = 1700000000.1234567;

/// A logger with a fixed clock whose lines go into a vector.
struct Captured {
  std::vector<std::string> lines;
  Logger logger{"controller", [] { return kStamp_s; },
                [this](std::string_view line) { lines.emplace_back(line); }};
};

TEST(Logger, WritesTheRos2ConsoleFormatWithTheNodeName) {
  Captured c;
  c.logger.info("configured");
  c.logger.warn("speed 3.5 km/h");
  c.logger.error("CAN bus off");
  c.logger.fatal("giving up");
  EXPECT_EQ(c.lines, (std::vector<std::string>{"[INFO] [1700000000.123457] [controller]: configured\n",
                                               "[WARN] [1700000000.123457] [controller]: speed 3.5 km/h\n",
                                               "[ERROR] [1700000000.123457] [controller]: CAN bus off\n",
                                               "[FATAL] [1700000000.123457] [controller]: giving up\n"}));
}

TEST(Logger, DropsMessagesBelowTheThreshold) {
  Captured c;
  c.logger.debug("hidden by default");
  EXPECT_TRUE(c.lines.empty());
  c.logger.set_level(LogLevel::Debug);
  c.logger.debug("now visible");
  ASSERT_EQ(c.lines.size(), 1U);
  EXPECT_EQ(c.lines[0], "[DEBUG] [1700000000.123457] [controller]: now visible\n");
  c.logger.set_level(LogLevel::Error);
  c.logger.warn("dropped");
  c.logger.error("kept");
  ASSERT_EQ(c.lines.size(), 2U);
  EXPECT_FALSE(c.logger.enabled(LogLevel::Warn));
  EXPECT_TRUE(c.logger.enabled(LogLevel::Fatal));
}

TEST(Logger, KeepsEveryMessageOnOneLine) {
  Captured c;
  c.logger.error("first\nsecond\r\n");
  ASSERT_EQ(c.lines.size(), 1U);
  EXPECT_EQ(c.lines[0], "[ERROR] [1700000000.123457] [controller]: first\\nsecond\\n\n");
}

TEST(Logger, DefaultSinkWritesWholeLinesToStderrFromManyThreads) {
  constexpr int kThreads = 4;
  constexpr int kLinesPerThread = 200;
  char path[] = "/tmp/ddc_core_log_XXXXXX";
  const int file = ::mkstemp(path);
  ASSERT_GE(file, 0);
  const int saved_stderr = ::dup(STDERR_FILENO);
  ASSERT_GE(saved_stderr, 0);
  ASSERT_GE(::dup2(file, STDERR_FILENO), 0);
  {
    const Logger logger("trainer", [] { return 12.5; });
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&logger, t] {
        for (int i = 0; i < kLinesPerThread; ++i)
          logger.info("thread " + std::to_string(t) + " line " + std::to_string(i));
      });
    }
    for (auto& thread : threads) thread.join();
  }
  ::dup2(saved_stderr, STDERR_FILENO);
  ::close(saved_stderr);
  ::close(file);

  std::ifstream in(path);
  std::string line;
  int count = 0;
  std::vector<int> next_line(kThreads, 0);
  while (std::getline(in, line)) {
    int thread = -1;
    int index = -1;
    ASSERT_EQ(std::sscanf(line.c_str(), "[INFO] [12.500000] [trainer]: thread %d line %d", &thread, &index),
              2)
        << "interleaved or malformed line: " << line;
    ASSERT_GE(thread, 0);
    ASSERT_LT(thread, kThreads);
    EXPECT_EQ(index, next_line[thread]++);  // each thread's lines in its own order
    EXPECT_EQ(line, "[INFO] [12.500000] [trainer]: thread " + std::to_string(thread) + " line " +
                        std::to_string(index));
    ++count;
  }
  std::remove(path);
  EXPECT_EQ(count, kThreads * kLinesPerThread);
}

TEST(Logger, LabelsAreRcutilsSeverities) {
  EXPECT_EQ(label(LogLevel::Debug), "DEBUG");
  EXPECT_EQ(label(LogLevel::Warn), "WARN");
  EXPECT_EQ(static_cast<int>(LogLevel::Fatal), 50);
}

}  // namespace
}  // namespace ddc::core
