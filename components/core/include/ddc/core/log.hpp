#pragma once
/// @file
/// One-line, node-prefixed logging in the ROS 2 console format:
/// `[INFO] [1700000000.123456] [node]: message`.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace ddc::core {

/// rcutils severities.
enum class LogLevel : std::uint8_t { Debug = 10, Info = 20, Warn = 30, Error = 40, Fatal = 50 };

/// "DEBUG", "INFO", "WARN", "ERROR", "FATAL".
std::string_view label(LogLevel level);

class Logger {
 public:
  /// Seconds since the Unix epoch, for the time stamp.
  using Clock = std::function<double()>;
  /// Receives one complete line, ending in '\n'.
  using Sink = std::function<void(std::string_view line)>;

  /// @param clock defaults to the system clock (log stamps are wall time, as in ROS 2).
  /// @param sink defaults to stderr, one write() per line so threads never interleave.
  explicit Logger(std::string node_name, Clock clock = {}, Sink sink = {});

  const std::string& node_name() const { return node_name_; }
  /// Messages below @p level are dropped. Default Info.
  void set_level(LogLevel level) { level_.store(level, std::memory_order_relaxed); }
  LogLevel level() const { return level_.load(std::memory_order_relaxed); }
  bool enabled(LogLevel level) const { return level >= this->level(); }

  /// Writes one line; newlines inside @p message are escaped as "\n" to keep it one line.
  void log(LogLevel level, std::string_view message) const;
  void debug(std::string_view message) const { log(LogLevel::Debug, message); }
  void info(std::string_view message) const { log(LogLevel::Info, message); }
  void warn(std::string_view message) const { log(LogLevel::Warn, message); }
  void error(std::string_view message) const { log(LogLevel::Error, message); }
  void fatal(std::string_view message) const { log(LogLevel::Fatal, message); }

  /// The line log() would write (without checking the level).
  std::string format(LogLevel level, double stamp_s, std::string_view message) const;

 private:
  std::string node_name_;
  Clock clock_;
  Sink sink_;
  std::atomic<LogLevel> level_{LogLevel::Info};
};

}  // namespace ddc::core
