#include "ddc/can/candump.hpp"

#include <cstdio>

namespace ddc::can {
namespace {

constexpr std::uint32_t kErrFlag = 0x20000000U;
constexpr std::int64_t kMaxTimestampSeconds = 9'000'000'000;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

class LineParser {
 public:
  LineParser(std::string_view line, std::string_view source, int number)
      : line_(line), source_(source), number_(number) {}

  LogRecord run() {
    LogRecord record;
    record.frame.timestamp = timestamp();
    skip_spaces();
    record.interface = std::string(word());
    if (record.interface.empty()) fail("missing interface name");
    skip_spaces();
    frame(word(), record.frame);
    skip_spaces();
    if (pos_ != line_.size()) fail("unexpected text after the frame: '" + std::string(line_.substr(pos_)) + "'");
    return record;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw CandumpError(std::string(source_) + ":" + std::to_string(number_) + ": " + what);
  }

  void skip_spaces() {
    while (pos_ < line_.size() && (line_[pos_] == ' ' || line_[pos_] == '\t' || line_[pos_] == '\r')) ++pos_;
  }
  std::string_view word() {
    const std::size_t begin = pos_;
    while (pos_ < line_.size() && line_[pos_] != ' ' && line_[pos_] != '\t' && line_[pos_] != '\r') ++pos_;
    return line_.substr(begin, pos_ - begin);
  }

  // "(seconds.fraction)" → nanoseconds since the epoch
  std::chrono::nanoseconds timestamp() {
    skip_spaces();
    if (pos_ >= line_.size() || line_[pos_] != '(') fail("expected '(' and a timestamp");
    ++pos_;
    std::int64_t seconds = 0;
    int digits = 0;
    while (pos_ < line_.size() && line_[pos_] >= '0' && line_[pos_] <= '9') {
      seconds = seconds * 10 + (line_[pos_++] - '0');
      // Nanoseconds since the epoch must fit in 64 bits (until the year 2262).
      if (++digits > 10 || seconds > kMaxTimestampSeconds) fail("timestamp seconds too large");
    }
    if (digits == 0 || pos_ >= line_.size() || line_[pos_] != '.') fail("timestamp must be (seconds.fraction)");
    ++pos_;
    std::int64_t nanos = 0;
    int fraction_digits = 0;
    while (pos_ < line_.size() && line_[pos_] >= '0' && line_[pos_] <= '9') {
      if (++fraction_digits > 9) fail("timestamp fraction has more than 9 digits");
      nanos = nanos * 10 + (line_[pos_++] - '0');
    }
    if (fraction_digits == 0) fail("timestamp must be (seconds.fraction)");
    for (int i = fraction_digits; i < 9; ++i) nanos *= 10;
    if (pos_ >= line_.size() || line_[pos_] != ')') fail("expected ')' after the timestamp");
    ++pos_;
    return std::chrono::seconds(seconds) + std::chrono::nanoseconds(nanos);
  }

  void frame(std::string_view text, CanFrame& f) {
    const std::size_t hash = text.find('#');
    if (hash == std::string_view::npos) fail("frame '" + std::string(text) + "' has no '#'");
    const std::string_view id_text = text.substr(0, hash);
    if (id_text.size() != 3 && id_text.size() != 8) {
      fail("id '" + std::string(id_text) + "' must have 3 (standard) or 8 (extended) hex digits");
    }
    std::uint32_t id = 0;
    for (char c : id_text) {
      const int v = hex_value(c);
      if (v < 0) fail("id '" + std::string(id_text) + "' is not hexadecimal");
      id = (id << 4) | static_cast<std::uint32_t>(v);
    }
    if (id_text.size() == 8) {
      if ((id & ~(kExtendedIdMax | kErrFlag)) != 0) fail("extended id '" + std::string(id_text) + "' exceeds 29 bits");
      f.error = (id & kErrFlag) != 0;
      f.extended = !f.error;
      id &= kExtendedIdMax;
    } else if (id > kStandardIdMax) {
      fail("standard id '" + std::string(id_text) + "' exceeds 0x7FF");
    }
    f.id = id;

    std::string_view rest = text.substr(hash + 1);
    if (!rest.empty() && rest.front() == '#') {  // CAN FD: ##<flags><data>
      rest.remove_prefix(1);
      const int flags = rest.empty() ? -1 : hex_value(rest.front());
      if (flags < 0) fail("CAN FD frame needs a hex flags digit after '##'");
      rest.remove_prefix(1);
      f.fd = true;
      f.bitrate_switch = (flags & 1) != 0;
      f.error_passive = (flags & 2) != 0;
    } else if (!rest.empty() && (rest.front() == 'R' || rest.front() == 'r')) {
      rest.remove_prefix(1);
      f.rtr = true;
      if (!rest.empty()) {
        if (rest.size() != 1 || rest.front() < '0' || rest.front() > '8') {
          fail("remote frame length '" + std::string(rest) + "' must be one digit 0..8");
        }
        f.length = static_cast<std::uint8_t>(rest.front() - '0');
      }
      return;
    }
    data(rest, f);
  }

  void data(std::string_view text, CanFrame& f) {
    const std::size_t max = f.fd ? kFdMaxLength : kClassicMaxLength;
    std::size_t n = 0;
    std::size_t i = 0;
    while (i < text.size()) {
      if (text[i] == '.') {
        ++i;
        continue;
      }
      if (text[i] == '_' && !f.fd) {  // "_<dlc>": classic DLC 9..15 on an 8-byte frame
        if (n != 8 || i + 2 != text.size() || hex_value(text[i + 1]) < 9) {
          fail("'_' must be followed by one DLC digit 9..F after 8 data bytes");
        }
        break;
      }
      if (i + 1 >= text.size()) fail("odd number of hex digits in data '" + std::string(text) + "'");
      const int hi = hex_value(text[i]);
      const int lo = hex_value(text[i + 1]);
      if (hi < 0 || lo < 0) fail("data '" + std::string(text) + "' is not hexadecimal");
      if (n >= max) fail("more than " + std::to_string(max) + " data bytes");
      f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
      i += 2;
    }
    if (!is_valid_length(n, f.fd)) fail(std::to_string(n) + " data bytes is not a CAN FD length");
    f.length = static_cast<std::uint8_t>(n);
  }

  std::string_view line_;
  std::string_view source_;
  int number_;
  std::size_t pos_ = 0;
};

}  // namespace

LogRecord parse_candump_line(std::string_view line, std::string_view source, int line_number) {
  return LineParser(line, source, line_number).run();
}

std::string format_candump_line(const CanFrame& frame, std::string_view interface) {
  const auto ns = frame.timestamp.count();
  const long long seconds = ns / 1'000'000'000;
  const long long micros = (ns % 1'000'000'000) / 1000;
  char head[48];
  std::snprintf(head, sizeof head, "(%010lld.%06lld) ", seconds, micros);
  std::string out = head;
  out += interface;
  out += ' ';
  char id[16];
  if (frame.error) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(frame.id | kErrFlag));
  } else {
    std::snprintf(id, sizeof id, frame.extended ? "%08X" : "%03X", static_cast<unsigned>(frame.id));
  }
  out += id;
  out += '#';
  if (frame.rtr) {
    out += 'R';
    if (frame.length > 0) out += static_cast<char>('0' + frame.length);
    return out;
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  if (frame.fd) {
    out += '#';
    out += kHex[(frame.bitrate_switch ? 1 : 0) | (frame.error_passive ? 2 : 0)];
  }
  for (std::uint8_t b : frame.payload()) {
    out += kHex[b >> 4];
    out += kHex[b & 0xF];
  }
  return out;
}

CandumpReader::CandumpReader(std::istream& in, std::string source) : in_(&in), source_(std::move(source)) {}

CandumpReader::CandumpReader(const std::string& path)
    : file_(std::make_unique<std::ifstream>(path)), in_(file_.get()), source_(path) {
  if (!*file_) throw CandumpError(path + ": cannot open candump log");
}

std::optional<LogRecord> CandumpReader::next() {
  while (std::getline(*in_, buffer_)) {
    ++line_;
    if (buffer_.find_first_not_of(" \t\r") == std::string::npos) continue;
    return parse_candump_line(buffer_, source_, line_);
  }
  if (in_->bad()) throw CandumpError(source_ + ":" + std::to_string(line_ + 1) + ": read error");
  return std::nullopt;
}

CandumpWriter::CandumpWriter(std::ostream& out) : out_(&out), source_("<stream>") {}

CandumpWriter::CandumpWriter(const std::string& path)
    : file_(std::make_unique<std::ofstream>(path, std::ios::trunc)), out_(file_.get()), source_(path) {
  if (!*file_) throw CandumpError(path + ": cannot create candump log");
}

void CandumpWriter::write(const CanFrame& frame, std::string_view interface) {
  *out_ << format_candump_line(frame, interface) << '\n';
  out_->flush();
  if (!*out_) throw CandumpError(source_ + ": write failed");
}

LogReplayTransport::LogReplayTransport(std::unique_ptr<CandumpReader> reader, std::optional<ReplayClock> clock,
                                       std::string interface_filter)
    : reader_(std::move(reader)), clock_(std::move(clock)), interface_filter_(std::move(interface_filter)) {
  if (!reader_) throw TransportError("log replay: no reader");
  if (clock_ && (!clock_->now || !clock_->sleep_for)) throw TransportError("log replay: clock needs now and sleep_for");
}

void LogReplayTransport::send(const CanFrame& frame) {
  throw TransportError("log replay is receive-only; cannot send frame " + format_id(frame));
}

void LogReplayTransport::close() {
  closed_ = true;
  next_.reset();
}

ReceiveResult LogReplayTransport::receive(std::chrono::milliseconds timeout) {
  ReceiveResult result;
  if (closed_) {
    result.status = ReceiveStatus::kClosed;
    return result;
  }
  while (!next_) {
    next_ = reader_->next();
    if (!next_) {
      result.status = ReceiveStatus::kEndOfStream;
      return result;
    }
    if (!interface_filter_.empty() && next_->interface != interface_filter_) next_.reset();
  }
  if (clock_) {
    const auto now = clock_->now();
    if (!first_log_time_) {
      first_log_time_ = next_->frame.timestamp;
      first_clock_time_ = now;
    }
    const auto due = first_clock_time_ + (next_->frame.timestamp - *first_log_time_);
    const auto wait = due - now;
    if (wait > timeout) {
      clock_->sleep_for(timeout);
      result.status = ReceiveStatus::kTimeout;
      return result;
    }
    if (wait.count() > 0) clock_->sleep_for(wait);
  }
  result.status = ReceiveStatus::kFrame;
  result.frame = next_->frame;
  next_.reset();
  ++stats_.frames_received;
  return result;
}

}  // namespace ddc::can
