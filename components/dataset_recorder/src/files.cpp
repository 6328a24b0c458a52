#include "ddc/dataset_recorder/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

namespace ddc::dataset_recorder {
namespace {

std::string errno_text(int error) { return std::strerror(error); }

std::string parent_dir(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

/// Writes all of @p text to @p fd, retrying on EINTR and short writes. Returns 0 or an errno.
int write_fully(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return ENOSPC;
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

}  // namespace

CsvLog::CsvLog(std::string path, std::string_view header) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RecorderError(path_ + ": cannot create: " + errno_text(errno));
  try {
    write_all(std::string(header) + "\n");
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

CsvLog::~CsvLog() {
  if (fd_ >= 0) ::close(fd_);  // errors were reportable through close(); a destructor cannot
}

void CsvLog::write_all(std::string_view text) {
  if (fd_ < 0) throw RecorderError(path_ + ": write after close");
  const int error = write_fully(fd_, text);
  if (error != 0) throw RecorderError(path_ + ": write failed: " + errno_text(error));
  bytes_ += text.size();
}

void CsvLog::append(std::string_view line) {
  if (line.find('\n') != std::string_view::npos) {
    throw RecorderError(path_ + ": a CSV line may not contain a line break");
  }
  std::string text;
  text.reserve(line.size() + 1);
  text.append(line);
  text.push_back('\n');
  write_all(text);
  ++lines_;
}

void CsvLog::close() {
  if (fd_ < 0) return;
  const int fd = std::exchange(fd_, -1);
  const bool synced = ::fsync(fd) == 0;
  const int sync_error = errno;
  const bool closed = ::close(fd) == 0;
  if (!synced) throw RecorderError(path_ + ": fsync failed: " + errno_text(sync_error));
  if (!closed) throw RecorderError(path_ + ": close failed: " + errno_text(errno));
}

void write_file_atomically(const std::string& path, std::string_view content) {
  std::string temp = path + ".tmp.XXXXXX";
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) throw RecorderError(path + ": cannot create a temporary file: " + errno_text(errno));
  int error = write_fully(fd, content);
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error == 0 && ::rename(temp.c_str(), path.c_str()) != 0) error = errno;
  if (error != 0) {
    ::unlink(temp.c_str());
    throw RecorderError(path + ": atomic write failed: " + errno_text(error));
  }
  // The rename is durable only once the directory entry is on disk.
  const int dir = ::open(parent_dir(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

std::vector<std::string> split_fields(std::string_view line, char separator) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = line.find(separator, start);
    if (at == std::string_view::npos) {
      fields.emplace_back(line.substr(start));
      return fields;
    }
    fields.emplace_back(line.substr(start, at - start));
    start = at + 1;
  }
}

CsvTable read_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RecorderError(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  if (text.empty()) throw RecorderError(path + ":1: empty file (no header)");

  CsvTable table;
  std::size_t start = 0;
  std::size_t line_number = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    ++line_number;
    if (end == std::string::npos) {  // no '\n': the line a kill interrupted
      if (line_number == 1) throw RecorderError(path + ":1: torn header");
      table.torn_last_line = true;
      break;
    }
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    if (line_number == 1) {
      table.columns = split_fields(line);
      continue;
    }
    std::vector<std::string> fields = split_fields(line);
    if (fields.size() != table.columns.size()) {
      throw RecorderError(path + ":" + std::to_string(line_number) + ": " + std::to_string(fields.size()) +
                          " fields, the header has " + std::to_string(table.columns.size()));
    }
    table.rows.push_back(std::move(fields));
  }
  return table;
}

}  // namespace ddc::dataset_recorder
