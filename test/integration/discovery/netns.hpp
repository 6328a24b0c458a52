#pragma once
// Network namespaces for the discovery and across-host tests: created with iproute2, removed by
// the destructor (also when an assertion fails), processes started inside with `ip netns exec`
// (which execs the program, so the child's pid, and its parent-death signal, are the program's).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <signal.h>
#include <unistd.h>

#include "process.hpp"

namespace ddc::test {

/// iproute2's `ip`, or "" when it is not installed.
inline std::string ip_program() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) return p;
  }
  return "";
}

/// Runs `ip ARGS...`; the output on failure.
inline std::optional<std::string> ip(const std::vector<std::string>& args) {
  const Finished f = run(ip_program(), args, std::chrono::seconds(10));
  if (f.exit_code == 0) return std::nullopt;
  std::string command = "ip";
  for (const auto& a : args) command += " " + a;
  return command + ": exit " + std::to_string(f.exit_code) + ": " + f.output;
}

/// Removes namespaces `ddc_t_<pid>_*` of test processes that no longer run (killed mid-test).
inline void remove_stale_namespaces() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/run/netns", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ddc_t_", 0) != 0) continue;
    const pid_t owner = static_cast<pid_t>(std::atol(name.c_str() + 6));
    if (owner > 0 && kill(owner, 0) != 0 && errno == ESRCH) ip({"netns", "del", name});
  }
}

/// A network namespace `ddc_t_<pid>_<tag>` with only `lo`, up; deleted by the destructor.
class NetNamespace {
 public:
  /// The reason namespaces cannot be made here, or nullopt when they can (probed once).
  static std::optional<std::string> unavailable() {
    if (ip_program().empty()) return "iproute2 (`ip`) is not installed";
    const std::string probe = "ddc_t_" + std::to_string(getpid()) + "_probe";
    if (auto error = ip({"netns", "add", probe})) {
      return "cannot create a network namespace (needs root or CAP_SYS_ADMIN): " + *error;
    }
    ip({"netns", "del", probe});
    return std::nullopt;
  }

  explicit NetNamespace(const std::string& tag) : name_("ddc_t_" + std::to_string(getpid()) + "_" + tag) {
    remove_stale_namespaces();
    ip({"netns", "del", name_});  // a leftover of this pid's earlier run, if any
    if (auto error = ip({"netns", "add", name_})) throw std::runtime_error(*error);
    created_ = true;
    if (auto error = exec({"link", "set", "lo", "up"})) throw std::runtime_error(*error);
  }
  ~NetNamespace() {
    if (created_) ip({"netns", "del", name_});
  }
  NetNamespace(const NetNamespace&) = delete;
  NetNamespace& operator=(const NetNamespace&) = delete;

  const std::string& name() const { return name_; }

  /// `ip -n <this> ARGS...`; the error text on failure.
  std::optional<std::string> exec(const std::vector<std::string>& args) const {
    std::vector<std::string> full = {"-n", name_};
    full.insert(full.end(), args.begin(), args.end());
    return ip(full);
  }

  /// An environment variable of every process started inside (over the test's own).
  void set_env(const std::string& name, const std::string& value) { env_[name] = value; }

  /// The working directory of every process started inside ("" = the test's).
  void set_working_directory(const std::string& dir) { cwd_ = dir; }

  /// The argument vector that runs @p program with @p args inside this namespace.
  std::vector<std::string> wrap(const std::string& program, const std::vector<std::string>& args) const {
    std::vector<std::string> full = {"netns", "exec", name_, "/usr/bin/env"};
    if (!cwd_.empty()) full.insert(full.end(), {"-C", cwd_});
    for (const auto& [k, v] : env_) full.push_back(k + "=" + v);
    full.push_back(program);
    full.insert(full.end(), args.begin(), args.end());
    return full;
  }

  /// Starts @p program inside; killed by the ChildProcess destructor.
  std::unique_ptr<ChildProcess> spawn(const std::string& program, const std::vector<std::string>& args) const {
    return std::make_unique<ChildProcess>(ip_program(), wrap(program, args));
  }

  /// Runs @p program inside to completion (bounded).
  Finished run(const std::string& program, const std::vector<std::string>& args,
               std::chrono::milliseconds timeout) const {
    return ddc::test::run(ip_program(), wrap(program, args), timeout);
  }

 private:
  std::string name_;
  bool created_ = false;
  std::map<std::string, std::string> env_;
  std::string cwd_;
};

/// Waits until @p link in @p ns has a carrier (LOWER_UP). A veth end reports it up to ~1 s after
/// `link set up`; a discovery-server client that sent its first messages before that stayed
/// undiscovered for 40 s in 2 runs of 3 (Fast DDS 2.9.1, measured), so nothing starts before it.
inline bool wait_for_carrier(const NetNamespace& ns, const std::string& link, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const Finished f = ns.run(ip_program(), {"link", "show", "dev", link}, std::chrono::seconds(10));
    if (f.exit_code == 0 && f.output.find("LOWER_UP") != std::string::npos) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

/// Skips the test with the reason when namespaces cannot be created here.
#define DDC_SKIP_WITHOUT_NETNS()                                                              \
  do {                                                                                        \
    if (const auto reason = ::ddc::test::NetNamespace::unavailable()) GTEST_SKIP() << *reason; \
  } while (false)

/// A scratch directory, removed with everything in it by the destructor.
class ScratchDir {
 public:
  ScratchDir() {
    char dir[] = "/tmp/ddc_netns_XXXXXX";
    if (mkdtemp(dir) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = dir;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string describe(const Finished& f) {
  return "exit " + std::to_string(f.exit_code) + (f.timed_out ? " (killed at the deadline)" : "") + ", output:\n" +
         f.output;
}

}  // namespace ddc::test
