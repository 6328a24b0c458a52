#pragma once
/// @file
/// Finds the program behind a launch file's `exec` / `cmd`.

#include <optional>
#include <string>
#include <vector>

#include "ddc/launch/description.hpp"

namespace ddc::launch {

/// Resolution order: a name with a '/' is a path (relative to the working directory); else
/// each directory of the exec path ($DDC_EXEC_PATH, colon-separated) in order; else the build
/// tree's table; else each directory of $PATH. Only regular files with execute permission
/// count, so a directory or a data file of the same name is skipped.
class ExecResolver {
 public:
  ExecResolver() = default;
  ExecResolver(ExecutableTable built_in, std::string exec_path, std::string path);
  /// The resolver of the launcher: @p built_in, $DDC_EXEC_PATH and $PATH of this process.
  static ExecResolver from_environment(ExecutableTable built_in);

  /// The absolute path of @p name, or nullopt when it is found nowhere.
  std::optional<std::string> resolve(const std::string& name) const;
  /// Why resolve() found nothing, for an error message: where it looked, or that the name is
  /// one of the build tree's executables that has not been built.
  std::string explain_missing(const std::string& name) const;

 private:
  ExecutableTable built_in_;
  std::vector<std::string> exec_path_;
  std::vector<std::string> path_;
};

/// True when @p path is a regular file this process may execute.
bool is_executable_file(const std::string& path);

}  // namespace ddc::launch
