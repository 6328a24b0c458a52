#include "ddc/launch/exec_resolver.hpp"

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <sys/stat.h>
#include <unistd.h>

namespace ddc::launch {

namespace {

std::vector<std::string> split_path_list(const std::string& text) {
  std::vector<std::string> dirs;
  std::stringstream in(text);
  for (std::string dir; std::getline(in, dir, ':');) {
    if (!dir.empty()) dirs.push_back(dir);
  }
  return dirs;
}

std::string absolute(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

}  // namespace

bool is_executable_file(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

ExecResolver::ExecResolver(ExecutableTable built_in, std::string exec_path, std::string path)
    : built_in_(std::move(built_in)), exec_path_(split_path_list(exec_path)), path_(split_path_list(path)) {}

ExecResolver ExecResolver::from_environment(ExecutableTable built_in) {
  const char* exec_path = std::getenv("DDC_EXEC_PATH");
  const char* path = std::getenv("PATH");
  return ExecResolver(std::move(built_in), exec_path ? exec_path : "", path ? path : "");
}

std::optional<std::string> ExecResolver::resolve(const std::string& name) const {
  if (name.empty()) return std::nullopt;
  if (name.find('/') != std::string::npos) {
    if (is_executable_file(name)) return absolute(name);
    return std::nullopt;
  }
  for (const std::string& dir : exec_path_) {
    const std::string candidate = dir + "/" + name;
    if (is_executable_file(candidate)) return absolute(candidate);
  }
  if (const auto it = built_in_.find(name); it != built_in_.end() && is_executable_file(it->second)) {
    return absolute(it->second);
  }
  for (const std::string& dir : path_) {
    const std::string candidate = dir + "/" + name;
    if (is_executable_file(candidate)) return absolute(candidate);
  }
  return std::nullopt;
}

std::string ExecResolver::explain_missing(const std::string& name) const {
  if (name.find('/') != std::string::npos) return "no executable file at that path";
  if (const auto it = built_in_.find(name); it != built_in_.end()) {
    return "a build-tree executable that is not built yet: " + it->second + " (cmake --build <dir> --target " + name + ")";
  }
  return "not in DDC_EXEC_PATH (" + std::to_string(exec_path_.size()) + " dirs), the build tree (" +
         std::to_string(built_in_.size()) + " executables) or PATH";
}

}  // namespace ddc::launch
