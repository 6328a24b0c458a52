#include "ddc/ddcnet/stream.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string_view>

namespace ddc::ddcnet {
namespace {

constexpr std::size_t kColumnCount = 7;
constexpr std::array<std::string_view, kColumnCount> kColumns = {
    "time_s",      "velocity_kmh", "acceleration_mps2", "joint_angle_deg", "joint_velocity_dps",
    "command_deg", "target_kmh"};

std::string where(const std::string& path, std::size_t line) {
  return path + ":" + std::to_string(line) + ": ";
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

// Shortest text that reads back to `value`.
std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

void check_header(const std::string& path, std::string_view header) {
  const std::vector<std::string_view> names = split_commas(header);
  for (std::string_view column : kColumns) {
    bool found = false;
    for (std::string_view name : names) found = found || trim(name) == column;
    if (!found) {
      throw StreamError(where(path, 1) + "header is missing column '" + std::string(column) +
                        "' (expected header '" + kStreamCsvHeader + "')");
    }
  }
  if (header != kStreamCsvHeader) {
    throw StreamError(where(path, 1) + "header '" + std::string(header) + "' is not exactly '" +
                      kStreamCsvHeader + "' (columns in another order or extra columns)");
  }
}

double parse_field(const std::string& path, std::size_t line, std::size_t column,
                   std::string_view text) {
  const std::string_view value_text = trim(text);
  double value = 0;
  const char* end = value_text.data() + value_text.size();
  const auto [ptr, ec] = std::from_chars(value_text.data(), end, value);
  if (value_text.empty() || ec != std::errc() || ptr != end) {
    throw StreamError(where(path, line) + std::string(kColumns[column]) + " = '" +
                      std::string(text) + "': not a number");
  }
  if (!std::isfinite(value)) {
    throw StreamError(where(path, line) + std::string(kColumns[column]) + " = '" +
                      std::string(text) + "': must be finite");
  }
  return value;
}

}  // namespace

std::vector<StreamRow> read_stream_csv(const std::string& path, std::size_t min_rows) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StreamError(path + ": cannot open stream CSV for reading");

  std::vector<StreamRow> rows;
  std::string line;
  std::size_t line_number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!header_seen) {
      check_header(path, line);
      header_seen = true;
      continue;
    }
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> fields = split_commas(line);
    if (fields.size() != kColumnCount) {
      throw StreamError(where(path, line_number) + "row has " + std::to_string(fields.size()) +
                        " fields, expected " + std::to_string(kColumnCount));
    }
    std::array<double, kColumnCount> v{};
    for (std::size_t c = 0; c < kColumnCount; ++c)
      v[c] = parse_field(path, line_number, c, fields[c]);
    const StreamRow row{v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
    if (!rows.empty() && !(row.time_s > rows.back().time_s)) {
      throw StreamError(where(path, line_number) + "time_s = " + shortest(row.time_s) +
                        ": must be greater than the previous row's " +
                        shortest(rows.back().time_s));
    }
    rows.push_back(row);
  }
  if (in.bad()) throw StreamError(path + ": read error");
  if (!header_seen) {
    throw StreamError(where(path, 1) + "empty file, expected header '" + kStreamCsvHeader + "'");
  }
  if (rows.size() < min_rows) {
    throw StreamError(where(path, line_number) + "only " + std::to_string(rows.size()) +
                      " data rows, need at least " + std::to_string(min_rows));
  }
  return rows;
}

namespace {
/// ": <reason>" of a failed stdio write (ENOSPC, EFBIG past RLIMIT_FSIZE, EIO), "" without one.
std::string errno_suffix(int error) { return error != 0 ? std::string(": ") + std::strerror(error) : std::string(); }
}  // namespace

void StreamCsvWriter::FileCloser::operator()(std::FILE* file) const { std::fclose(file); }

StreamCsvWriter::StreamCsvWriter(const std::string& path)
    : path_(path), file_(std::fopen(path.c_str(), "wb")) {
  if (!file_) throw StreamError(path + ": cannot open stream CSV for writing: " + std::strerror(errno));
  errno = 0;
  if (std::fprintf(file_.get(), "%s\n", kStreamCsvHeader) < 0 || std::fflush(file_.get()) != 0) {
    throw StreamError(path + ":1: cannot write header" + errno_suffix(errno));
  }
}

void StreamCsvWriter::append(const StreamRow& row) {
  const std::array<double, kColumnCount> values = {
      row.time_s,          row.velocity_kmh,       row.acceleration_mps2,
      row.joint_angle_deg, row.joint_velocity_dps, row.command_deg,
      row.target_kmh};
  // Shortest text that reads back to the same double.
  std::array<char, kColumnCount * 32> buffer{};
  char* out = buffer.data();
  char* const end = buffer.data() + buffer.size();
  for (std::size_t c = 0; c < kColumnCount; ++c) {
    if (!std::isfinite(values[c])) {
      throw StreamError(where(path_, line_ + 1) + std::string(kColumns[c]) + " = " +
                        shortest(values[c]) + ": must be finite");
    }
    if (c > 0) *out++ = ',';
    out = std::to_chars(out, end, values[c]).ptr;
  }
  *out++ = '\n';
  const auto length = static_cast<std::size_t>(out - buffer.data());
  errno = 0;
  if (std::fwrite(buffer.data(), 1, length, file_.get()) != length ||
      std::fflush(file_.get()) != 0) {
    throw StreamError(where(path_, line_ + 1) + "write error" + errno_suffix(errno));
  }
  ++line_;
}

}  // namespace ddc::ddcnet
