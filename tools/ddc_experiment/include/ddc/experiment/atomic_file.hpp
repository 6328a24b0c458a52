#pragma once
/// @file
/// Whole-file writes that a crash never leaves half done.

#include <stdexcept>
#include <string>
#include <string_view>

namespace ddc::experiment {

/// A file could not be written; the message names the path and the system error.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes @p contents to a temporary file beside @p path, fsyncs it and renames it over
/// @p path, so readers see the old file or the new one, never a part.
/// @throws OutputError naming the path and errno text.
void write_file_atomically(const std::string& path, std::string_view contents);

}  // namespace ddc::experiment
