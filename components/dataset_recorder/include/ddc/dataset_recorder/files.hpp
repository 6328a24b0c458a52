#pragma once
/// @file
/// The recorder's file primitives: an append-only CSV log that survives SIGKILL, whole files
/// written atomically, and a reader for the per-topic CSVs. No DDS.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ddc::dataset_recorder {

/// A file or directory that cannot be created, written or read, a malformed CSV or metadata
/// file, or a recorder used out of order. The message names the path (and line).
class RecorderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An append-only CSV file.
///
/// Every append() hands the whole line and its '\n' to one write(2) on an O_APPEND descriptor
/// (looping only on a short write), with no user-space buffer: a process killed with SIGKILL
/// loses nothing already appended, and at most the line being written, which is then left
/// without its '\n' (a *torn* last line; read_csv() drops it, trainer::load_dataset() too).
class CsvLog {
 public:
  /// Creates @p path, which must not exist (O_EXCL: a session never overwrites a file), and
  /// writes @p header as its first line. @throws RecorderError "path: reason".
  CsvLog(std::string path, std::string_view header);
  ~CsvLog();
  CsvLog(const CsvLog&) = delete;
  CsvLog& operator=(const CsvLog&) = delete;

  /// Appends @p line (without '\n'; it must not contain one). @throws RecorderError
  /// "path: write failed: No space left on device" etc.; the log stays usable for close().
  void append(std::string_view line);
  /// fsync and close. Idempotent. @throws RecorderError when fsync or close fails.
  void close();

  const std::string& path() const { return path_; }
  std::uint64_t lines() const { return lines_; }  ///< data lines appended (header excluded)
  std::uint64_t bytes() const { return bytes_; }  ///< bytes in the file, header included

 private:
  void write_all(std::string_view text);

  std::string path_;
  int fd_ = -1;
  std::uint64_t lines_ = 0;
  std::uint64_t bytes_ = 0;
};

/// Writes @p content to @p path atomically: a temporary file in the same directory, fsync,
/// rename over @p path, fsync of the directory. Readers see the old or the new file, never a
/// mix. @throws RecorderError naming the path.
void write_file_atomically(const std::string& path, std::string_view content);

/// A parsed recorder CSV.
struct CsvTable {
  std::vector<std::string> columns;             ///< the header's fields
  std::vector<std::vector<std::string>> rows;   ///< each with columns.size() fields
  bool torn_last_line = false;                  ///< a final line without '\n' was dropped
};

/// Reads a CSV written through CsvLog: a header line, then rows with exactly as many
/// comma-separated fields as the header. A final line without its '\n' (torn by a kill) is
/// dropped and flagged. @throws RecorderError "path:line: reason" for a missing file, an empty
/// file, or a complete row with the wrong number of fields.
CsvTable read_csv(const std::string& path);

/// Splits at every comma (no quoting: the recorder never writes a comma inside a field).
std::vector<std::string> split_fields(std::string_view line, char separator = ',');

}  // namespace ddc::dataset_recorder
