#include "ddc/experiment/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace ddc::experiment {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path) {
  throw OutputError(path + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

void write_file_atomically(const std::string& path, std::string_view contents) {
  // Same directory as the target, so rename() never crosses a file system.
  std::string temp = path + ".tmp.XXXXXX";
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) fail("cannot create temporary file", path);
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      ::unlink(temp.c_str());
      fail("write failed", path);
    }
    written += static_cast<std::size_t>(n);
  }
  // mkstemp creates 0600; results are ordinary shared files.
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0) {
    ::close(fd);
    ::unlink(temp.c_str());
    fail("fsync failed", path);
  }
  if (::close(fd) != 0) {
    ::unlink(temp.c_str());
    fail("close failed", path);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    ::unlink(temp.c_str());
    fail("rename failed", path);
  }
}

}  // namespace ddc::experiment
