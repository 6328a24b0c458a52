#pragma once
// Child processes for the two-process tests: spawn with a bounded wait, output captured to a file.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace ddc::test {

/// Output and exit status of a finished child. exit_code is -1 when it was killed at the deadline.
struct Finished {
  int exit_code = -1;
  bool timed_out = false;
  std::string output;  ///< stdout and stderr
};

class ChildProcess {
 public:
  /// Starts @p program with @p args; the environment is this process's (ROS_DOMAIN_ID etc.).
  ChildProcess(const std::string& program, const std::vector<std::string>& args) {
    char path[] = "/tmp/ddc_test_child_XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) throw std::runtime_error("mkstemp failed");
    output_path_ = path;
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive a test that dies without cleaning up
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(program.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      std::perror("execv");
      _exit(127);
    }
    close(fd);
  }
  ~ChildProcess() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    std::remove(output_path_.c_str());
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig) { kill(pid_, sig); }

  /// Waits up to @p timeout for the child to exit; kills it after that.
  Finished wait(std::chrono::milliseconds timeout) {
    Finished f;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    for (;;) {
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) break;
      if (std::chrono::steady_clock::now() >= deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        f.timed_out = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    reaped_ = true;
    if (!f.timed_out && WIFEXITED(status)) f.exit_code = WEXITSTATUS(status);
    f.output = output();
    return f;
  }

  /// For a failure message: whether the child still runs (or how it ended), and its output so
  /// far. Does not reap it.
  std::string describe() const {
    std::string state = "running";
    siginfo_t info{};
    if (reaped_) {
      state = "reaped";
    } else if (waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid_) {
      state = info.si_code == CLD_EXITED ? "exited with status " + std::to_string(info.si_status)
                                         : "killed by signal " + std::to_string(info.si_status);
    }
    return "child " + std::to_string(pid_) + " (" + state + "), output so far:\n" + output();
  }

  std::string output() const {
    std::ifstream in(output_path_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  std::string output_path_;
};

/// Runs a program to completion (bounded by @p timeout).
inline Finished run(const std::string& program, const std::vector<std::string>& args,
                    std::chrono::milliseconds timeout = std::chrono::milliseconds(60000)) {
  ChildProcess child(program, args);
  return child.wait(timeout);
}

/// Every test uses its own domain and loopback-only UDP (config/dds/udp_loopback.xml).
inline void use_loopback_domain(int domain_id) {
  setenv("ROS_DOMAIN_ID", std::to_string(domain_id).c_str(), 1);
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", DDC_UDP_LOOPBACK_PROFILE, 1);
}

}  // namespace ddc::test
