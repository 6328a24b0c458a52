#pragma once
/// @file candump.hpp
/// @brief candump -L log files (can-utils): parse, write, and replay as a CanTransport.
///
/// One frame per line: `(1700000000.123456) can0 123#DEADBEEF`. Standard ids have 3 hex
/// digits, extended ids 8; `123#R` (optionally `123#R4`) is a remote frame; `123##1<data>` a
/// CAN FD frame whose hex digit after `##` holds the FD flags (1 = BRS, 2 = ESI); error
/// frames carry the 0x20000000 flag in an 8-digit id. Data bytes may be separated by '.'.

#include <chrono>
#include <fstream>
#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "ddc/can/transport.hpp"

namespace ddc::can {

/// Malformed log line; the message starts with "source:line: ".
class CandumpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LogRecord {
  CanFrame frame;         ///< frame.timestamp = the logged time since the epoch
  std::string interface;  ///< e.g. "can0"
};

/// Parses one line (without the newline). Throws CandumpError "source:line: ...".
LogRecord parse_candump_line(std::string_view line, std::string_view source = "<line>", int line_number = 1);
/// Formats one line (no newline); the timestamp is printed with microsecond resolution.
std::string format_candump_line(const CanFrame& frame, std::string_view interface);

/// Reads records one by one; blank lines are skipped.
class CandumpReader {
 public:
  /// Reads from a stream owned by the caller; `source` names it in errors.
  CandumpReader(std::istream& in, std::string source);
  /// Opens a file; throws CandumpError naming the path if it cannot be opened.
  explicit CandumpReader(const std::string& path);

  /// The next record, or nullopt at the end. Throws CandumpError for a malformed line.
  std::optional<LogRecord> next();
  /// Number of the last line read (1-based).
  int line_number() const { return line_; }

 private:
  std::unique_ptr<std::ifstream> file_;
  std::istream* in_;
  std::string source_;
  int line_ = 0;
  std::string buffer_;
};

/// Writes records and flushes after each line, so a killed recorder loses at most one line.
/// (A log is a stream, not a document: it is appended in place, not renamed into place.)
class CandumpWriter {
 public:
  explicit CandumpWriter(std::ostream& out);
  /// Creates or truncates `path`; throws CandumpError if it cannot be opened.
  explicit CandumpWriter(const std::string& path);
  /// Throws CandumpError if the write fails.
  void write(const CanFrame& frame, std::string_view interface);

 private:
  std::unique_ptr<std::ofstream> file_;
  std::ostream* out_;
  std::string source_;
};

/// Injected time for paced replay: `now` is any monotonic clock, `sleep_for` waits.
struct ReplayClock {
  std::function<std::chrono::nanoseconds()> now;
  std::function<void(std::chrono::nanoseconds)> sleep_for;
};

/// Replays a candump log as a receive-only transport. Without a clock frames come as fast as
/// receive() is called; with one, each frame is released when as much time has passed on the
/// clock since the first frame as the log shows between them (receive() sleeps through the
/// injected sleeper only, at most `timeout` per call).
class LogReplayTransport final : public CanTransport {
 public:
  /// @param interface_filter if not empty, only records of this interface are replayed.
  LogReplayTransport(std::unique_ptr<CandumpReader> reader, std::optional<ReplayClock> clock = std::nullopt,
                     std::string interface_filter = {});

  /// Always throws TransportError: a log replay cannot transmit.
  void send(const CanFrame& frame) override;
  /// Throws CandumpError for a malformed line.
  ReceiveResult receive(std::chrono::milliseconds timeout) override;
  void close() override;
  TransportStats stats() const override { return stats_; }

 private:
  std::unique_ptr<CandumpReader> reader_;
  std::optional<ReplayClock> clock_;
  std::string interface_filter_;
  std::optional<LogRecord> next_;  // read ahead, waiting for its time
  std::optional<std::chrono::nanoseconds> first_log_time_;
  std::chrono::nanoseconds first_clock_time_{0};
  bool closed_ = false;
  TransportStats stats_;
};

}  // namespace ddc::can
