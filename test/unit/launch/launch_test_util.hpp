#pragma once
// Temporary launch files and fake executables for the launch_core tests.
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "ddc/launch/parser.hpp"

namespace ddc::launch::test {

/// A fresh directory under /tmp, removed with the object.
class TempDir {
 public:
  TempDir() {
    char pattern[] = "/tmp/ddc_launch_test_XXXXXX";
    path_ = ::mkdtemp(pattern);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

  /// Writes @p text to path()/name; returns the full path.
  std::string write(const std::string& name, const std::string& text) const {
    const std::string file = path_ + "/" + name;
    std::filesystem::create_directories(std::filesystem::path(file).parent_path());
    std::ofstream(file) << text;
    return file;
  }
  /// An executable shell script path()/name.
  std::string executable(const std::string& name) const {
    const std::string file = write(name, "#!/bin/sh\nexit 0\n");
    ::chmod(file.c_str(), 0755);
    return file;
  }

 private:
  std::string path_;
};

}  // namespace ddc::launch::test
