#include "ddc/core/log.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <utility>

namespace ddc::core {
namespace {

double system_clock_s() {
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  return std::chrono::duration<double>(since_epoch).count();
}

/// One write() per line (retried on partial writes) so concurrent lines never interleave.
void write_stderr(std::string_view line) {
  while (!line.empty()) {
    const ssize_t written = ::write(STDERR_FILENO, line.data(), line.size());
    if (written < 0) {
      if (errno == EINTR) continue;
      return;  // nowhere left to report a failing stderr
    }
    line.remove_prefix(static_cast<std::size_t>(written));
  }
}

}  // namespace

std::string_view label(LogLevel level) {
  switch (level) {
    case LogLevel::Debug: return "DEBUG";
    case LogLevel::Info: return "INFO";
    case LogLevel::Warn: return "WARN";
    case LogLevel::Error: return "ERROR";
    case LogLevel::Fatal: return "FATAL";
  }
  return "UNKNOWN";
}

Logger::Logger(std::string node_name, Clock clock, Sink sink)
    : node_name_(std::move(node_name)),
      clock_(clock ? std::move(clock) : Clock(system_clock_s)),
      sink_(sink ? std::move(sink) : Sink(write_stderr)) {}

std::string Logger::format(LogLevel level, double stamp_s, std::string_view message) const {
  char stamp[32];
  const int stamp_length = std::snprintf(stamp, sizeof stamp, "%.6f", stamp_s);
  std::string line;
  line.reserve(message.size() + node_name_.size() + 40);
  line += '[';
  line += label(level);
  line += "] [";
  // snprintf truncates absurd stamps; never read past what it wrote.
  line.append(stamp, std::min(sizeof stamp - 1, static_cast<std::size_t>(std::max(stamp_length, 0))));
  line += "] [";
  line += node_name_;
  line += "]: ";
  for (const char c : message) {
    if (c == '\n') {
      line += "\\n";
    } else if (c != '\r') {
      line += c;
    }
  }
  line += '\n';
  return line;
}

void Logger::log(LogLevel level, std::string_view message) const {
  if (!enabled(level)) return;
  sink_(format(level, clock_(), message));
}

}  // namespace ddc::core
