#include "ddc/launch/supervisor.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace ddc::launch {

namespace {

using Clock = std::chrono::steady_clock;

void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // a closed stdout (EPIPE, SIGPIPE ignored) or a full disk: nowhere to report it
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

std::string utc_now(bool for_file_name) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[64];
  if (for_file_name) {
    std::strftime(text, sizeof text, "%Y-%m-%dT%H-%M-%SZ", &tm);
    return text;
  }
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &tm);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  char out[80];
  std::snprintf(out, sizeof out, "%s.%03dZ", text, static_cast<int>(ms));
  return out;
}

std::string shell_quote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./:=,+@%") ==
                           std::string::npos) {
    return word;
  }
  std::string out = "'";
  for (char c : word) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

/// A process's argv and environment as the NUL-terminated arrays execve takes, built before
/// fork(): between fork and exec the child may only make async-signal-safe calls.
struct ExecImage {
  std::vector<std::string> argv_storage;
  std::vector<std::string> env_storage;
  std::vector<char*> argv;
  std::vector<char*> envp;
  explicit ExecImage(const Process& p) : argv_storage(p.argv) {
    for (const auto& [k, v] : p.environment) env_storage.push_back(k + "=" + v);
    for (auto& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    for (auto& e : env_storage) envp.push_back(e.data());
    envp.push_back(nullptr);
  }
};

}  // namespace

void block_launcher_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGCHLD);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

void Console::line(const std::string& text) {
  std::lock_guard lock(mutex_);
  write_all(STDOUT_FILENO, text.data(), text.size());
  if (text.empty() || text.back() != '\n') write_all(STDOUT_FILENO, "\n", 1);
}

RunLog::RunLog(std::string dir, Console& console) : dir_(std::move(dir)), console_(console) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("cannot create log directory '" + dir_ + "': " + ec.message());
  const std::string path = dir_ + "/launch.log";
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
}

RunLog::~RunLog() {
  if (fd_ >= 0) ::close(fd_);
}

void RunLog::event(const std::string& text) {
  const std::string line = utc_now(false) + " " + text + "\n";
  {
    std::lock_guard lock(mutex_);
    write_all(fd_, line.data(), line.size());
  }
  console_.line("[ddc_launch] " + text);
}

void RunLog::write(const std::string& text) {
  std::lock_guard lock(mutex_);
  write_all(fd_, text.data(), text.size());
}

std::string make_default_run_dir() {
  const char* root_env = std::getenv("DDC_LOG_DIR");
  const std::filesystem::path root = (root_env != nullptr && *root_env != '\0') ? root_env : "log/launch";
  const std::string name = utc_now(true) + "-" + std::to_string(::getpid());
  std::error_code ec;
  std::filesystem::create_directories(root / name, ec);
  if (ec) throw std::runtime_error("cannot create log directory '" + (root / name).string() + "': " + ec.message());
  // `latest` is a convenience: replace it atomically-enough, and never fail the launch over it.
  const std::filesystem::path latest = root / "latest";
  std::filesystem::remove(latest, ec);
  std::filesystem::create_directory_symlink(name, latest, ec);
  return (root / name).string();
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = strsignal(sig);
    return "killed by signal " + std::to_string(sig) + " (" + (name ? name : "?") + ")";
  }
  return "status " + std::to_string(status);
}

std::string log_file_name(const std::string& label) {
  std::string name = label;
  std::replace(name.begin(), name.end(), '/', '.');
  return name + ".log";
}

std::string shell_join(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) {
    if (!out.empty()) out += ' ';
    out += shell_quote(a);
  }
  return out;
}

namespace {

void describe_parameters(std::ostringstream& out, const NodeParameters& params, const char* indent) {
  for (const auto& f : params.files) out << indent << "params file: " << f << '\n';
  for (const auto& v : params.values) out << indent << "param: " << v.name << " := " << v.value << '\n';
}

}  // namespace

std::string describe(const LaunchDescription& d) {
  std::ostringstream out;
  out << "launch file: " << d.file << '\n';
  if (!d.arguments.empty()) out << "arguments:\n";
  for (const auto& a : d.arguments) {
    out << "  " << a.name << " := " << a.value;
    if (a.default_value) out << "  (default: " << *a.default_value << ")";
    if (!a.description.empty()) out << "  # " << a.description;
    out << '\n';
  }
  out << "processes, in start order (" << d.processes.size() << "):\n";
  int index = 0;
  for (const Process& p : d.processes) {
    out << "  [" << ++index << "] " << to_string(p.kind) << " " << p.label << "  (" << p.where.text() << ")\n";
    out << "      command: " << shell_join(p.argv) << '\n';
    if (!p.working_directory.empty()) out << "      cwd: " << p.working_directory << '\n';
    for (const auto& [k, v] : p.environment_changes) out << "      env: " << k << "=" << v << '\n';
    describe_parameters(out, p.parameters, "      ");
    out << "      output: " << to_string(p.output) << ", respawn: " << (p.respawn ? "true" : "false");
    if (p.respawn) out << " after " << p.respawn_delay_s << " s";
    if (p.kind == ProcessKind::Node) out << ", shutdown: " << (p.lifecycle_driven ? "lifecycle then SIGTERM" : "SIGTERM");
    out << '\n';
    for (const ComposableNode& c : p.composable_nodes) {
      out << "      composable node " << (c.full_name.empty() ? "(default name)" : c.full_name) << ": plugin "
          << c.plugin << "  (" << c.where.text() << ")\n";
      describe_parameters(out, c.parameters, "        ");
    }
  }
  return out.str();
}

std::string list_nodes(const LaunchDescription& d) {
  std::vector<std::array<std::string, 3>> rows{{"NAME", "EXEC", "CONTAINER"}};
  for (const Process& p : d.processes) {
    if (p.kind == ProcessKind::Node) rows.push_back({p.label, p.exec, "-"});
    for (const ComposableNode& c : p.composable_nodes) {
      rows.push_back({c.full_name.empty() ? "(default name)" : c.full_name, c.plugin, p.label});
    }
  }
  std::size_t w0 = 0, w1 = 0;
  for (const auto& r : rows) {
    w0 = std::max(w0, r[0].size());
    w1 = std::max(w1, r[1].size());
  }
  std::ostringstream out;
  for (const auto& r : rows) {
    out << r[0] << std::string(w0 - r[0].size() + 2, ' ') << r[1] << std::string(w1 - r[1].size() + 2, ' ') << r[2] << '\n';
  }
  return out.str();
}

// --- output of the children ----------------------------------------------------------------------

/// One thread that reads every child's output pipe: each complete line goes to the log file of
/// its process and, "[label] "-prefixed, to the console when the process's output says so. A
/// thread of its own so that a child never blocks on a full pipe while the main thread waits
/// in a lifecycle call.
class Supervisor::OutputPump {
 public:
  explicit OutputPump(Console& console) : console_(console), wake_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
    if (wake_ < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
    thread_ = std::thread([this] { loop(); });
  }
  ~OutputPump() {
    stop_ = true;
    notify();
    thread_.join();
    for (auto& s : streams_) close_stream(s);
    ::close(wake_);
  }
  OutputPump(const OutputPump&) = delete;
  OutputPump& operator=(const OutputPump&) = delete;

  /// Takes ownership of @p fd.
  void add(int fd, const std::string& label, bool to_screen, const std::string& log_path) {
    Stream s;
    s.fd = fd;
    s.prefix = "[" + label + "] ";
    s.to_screen = to_screen;
    s.log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    {
      std::lock_guard lock(mutex_);
      pending_.push_back(std::move(s));
    }
    notify();
  }

  /// Waits (bounded) until every pipe has reached end of file, so the last lines of the
  /// children are written before the launcher exits.
  void drain(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      {
        std::lock_guard lock(mutex_);
        if (pending_.empty() && open_streams_.load() == 0) return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

 private:
  struct Stream {
    int fd = -1;
    int log_fd = -1;
    std::string prefix;
    bool to_screen = false;
    std::string partial;
  };

  void notify() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_, &one, sizeof one);
  }

  void emit(Stream& s, std::string_view line) {
    std::string text(line);
    text += '\n';
    if (s.log_fd >= 0) write_all(s.log_fd, text.data(), text.size());
    if (s.to_screen) console_.line(s.prefix + text);
  }

  static void close_stream(Stream& s) {
    if (s.fd >= 0) ::close(s.fd);
    if (s.log_fd >= 0) ::close(s.log_fd);
    s.fd = s.log_fd = -1;
  }

  void loop() {
    std::vector<pollfd> fds;
    char buffer[65536];
    while (true) {
      {
        std::lock_guard lock(mutex_);
        for (auto& s : pending_) streams_.push_back(std::move(s));
        pending_.clear();
      }
      open_streams_ = streams_.size();
      if (stop_ && streams_.empty()) return;
      fds.assign(1, pollfd{wake_, POLLIN, 0});
      for (const auto& s : streams_) fds.push_back(pollfd{s.fd, POLLIN, 0});
      // When stopping, keep reading what is already in the pipes but do not wait for more.
      const int r = ::poll(fds.data(), fds.size(), stop_ ? 0 : -1);
      if (r < 0 && errno != EINTR) return;
      if (fds[0].revents != 0) {
        std::uint64_t value = 0;
        [[maybe_unused]] const ssize_t n = ::read(wake_, &value, sizeof value);
      }
      bool any_data = false;
      for (std::size_t i = 1; i < fds.size(); ++i) {
        if (fds[i].revents == 0) continue;
        Stream& s = streams_[i - 1];
        const ssize_t n = ::read(s.fd, buffer, sizeof buffer);
        if (n > 0) {
          any_data = true;
          s.partial.append(buffer, static_cast<std::size_t>(n));
          std::size_t start = 0;
          for (std::size_t nl; (nl = s.partial.find('\n', start)) != std::string::npos; start = nl + 1) {
            emit(s, std::string_view(s.partial).substr(start, nl - start));
          }
          s.partial.erase(0, start);
        } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
          if (!s.partial.empty()) emit(s, s.partial);
          close_stream(s);
        }
      }
      streams_.erase(std::remove_if(streams_.begin(), streams_.end(), [](const Stream& s) { return s.fd < 0; }),
                     streams_.end());
      if (stop_ && !any_data) {
        for (auto& s : streams_) {
          if (!s.partial.empty()) emit(s, s.partial);
          close_stream(s);
        }
        streams_.clear();
      }
    }
  }

  Console& console_;
  int wake_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> open_streams_{0};
  std::mutex mutex_;
  std::vector<Stream> pending_;
  std::vector<Stream> streams_;  // output thread only
  std::thread thread_;
};

// --- supervision -------------------------------------------------------------------------------

struct Supervisor::Slot {
  const Process* process = nullptr;
  pid_t pid = -1;  ///< the running leader (also the process group id); -1 = not running
  pid_t pgid = -1;
  bool ever_started = false;
  std::optional<Clock::time_point> respawn_at;
  std::vector<std::string> loaded;  ///< container: full names of the loaded nodes, in load order
  bool clean = true;                ///< false once it ended badly during shutdown
  bool sent_term = false;
  bool sent_kill = false;
};

Supervisor::Supervisor(const LaunchDescription& description, NodeControl& control, RunLog& log, Console& console,
                       SupervisorOptions options)
    : description_(description), control_(control), log_(log), console_(console), options_(options) {
  for (const Process& p : description_.processes) {
    auto slot = std::make_unique<Slot>();
    slot->process = &p;
    slots_.push_back(std::move(slot));
  }
  // Orphaned grandchildren are re-parented to us instead of init, so reap() sees them and the
  // final sweep can wait for them.
  ::prctl(PR_SET_CHILD_SUBREAPER, 1);
  pump_ = std::make_unique<OutputPump>(console_);
}

Supervisor::~Supervisor() {
  for (auto& slot : slots_) {
    if (slot->pgid > 0) ::kill(-slot->pgid, SIGKILL);
  }
  // Reap everything we can (bounded: a process in uninterruptible sleep cannot stop us forever).
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < deadline) {
    const pid_t r = ::waitpid(-1, nullptr, WNOHANG);
    if (r < 0) break;  // ECHILD: none left
    if (r == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  pump_.reset();
}

void Supervisor::start(Slot& slot) {
  const Process& p = *slot.process;
  ExecImage image(p);
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
  const pid_t launcher = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: async-signal-safe calls only.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != launcher) _exit(126);  // the launcher died before the prctl took hold
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigaction(SIGPIPE, &dfl, nullptr);
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    if (!p.working_directory.empty() && ::chdir(p.working_directory.c_str()) != 0) _exit(126);
    ::execve(image.argv[0], image.argv.data(), image.envp.data());
    const char message[] = "ddc_launch: execve failed\n";
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, message, sizeof message - 1);
    _exit(127);
  }
  // Also from the parent, so the group exists before we might signal it (no race with the child).
  ::setpgid(pid, pid);
  ::close(pipe_fds[1]);
  slot.pid = pid;
  slot.pgid = pid;
  slot.respawn_at.reset();
  slot.sent_term = slot.sent_kill = false;
  const bool screen = p.output == Output::Screen || p.output == Output::Both;
  pump_->add(pipe_fds[0], p.label, screen, log_.dir() + "/" + log_file_name(p.label));
  log_.event(std::string(slot.ever_started ? "respawned " : "started ") + p.label + " pid " + std::to_string(pid) +
             ": " + shell_join(p.argv));
  slot.ever_started = true;
}

bool Supervisor::load_composables(Slot& slot) {
  slot.loaded.clear();
  for (const ComposableNode& c : slot.process->composable_nodes) {
    try {
      const std::string name = control_.load(*slot.process, c, options_.load_timeout);
      slot.loaded.push_back(name);
      log_.event("loaded " + name + " (" + c.plugin + ") into " + slot.process->label);
    } catch (const std::exception& e) {
      log_.event("cannot load " + (c.full_name.empty() ? c.plugin : c.full_name) + " into " + slot.process->label +
                 " (" + c.where.text() + "): " + e.what());
      return false;
    }
    reap();
    if (slot.pid < 0) return false;  // the container died while loading
  }
  return true;
}

void Supervisor::request_stop(const std::string& why, bool failure) {
  if (failure) failed_ = true;
  if (stopping_) return;
  stopping_ = true;
  log_.event("shutting down: " + why);
}

void Supervisor::poll(std::chrono::milliseconds timeout) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGCHLD);
  const auto ms = std::max<std::int64_t>(0, timeout.count());
  timespec ts{static_cast<time_t>(ms / 1000), static_cast<long>((ms % 1000) * 1000000)};
  const int sig = ::sigtimedwait(&set, nullptr, &ts);
  if (sig == SIGINT || sig == SIGTERM) {
    const std::string name = sig == SIGINT ? "SIGINT" : "SIGTERM";
    if (stopping_) {
      if (!hurry_) log_.event("received " + name + " again: killing what is left");
      hurry_ = true;
    } else {
      request_stop("received " + name, false);
    }
  }
  reap();
}

void Supervisor::reap() {
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(-1, &status, WNOHANG);
    if (r <= 0) return;
    const auto it = std::find_if(slots_.begin(), slots_.end(), [r](const auto& s) { return s->pid == r; });
    if (it != slots_.end()) {
      on_exit(**it, status);
    } else {
      log_.event("reaped orphan pid " + std::to_string(r) + " (" + describe_status(status) + ")");
    }
  }
}

void Supervisor::on_exit(Slot& slot, int status) {
  const Process& p = *slot.process;
  log_.event("exited " + p.label + " pid " + std::to_string(slot.pid) + ": " + describe_status(status));
  // What the leader leaves behind in its group (grandchildren) goes with it.
  ::kill(-slot.pgid, SIGKILL);
  slot.pid = -1;
  slot.pgid = -1;  // never signal that number again: once the group is empty it may be reused
  const bool ok_exit = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  const bool our_term = slot.sent_term && !slot.sent_kill && WIFSIGNALED(status) &&
                        (WTERMSIG(status) == SIGTERM || WTERMSIG(status) == SIGINT);
  if (stopping_) {
    if (!(ok_exit || our_term)) slot.clean = false;
    return;
  }
  if (p.respawn) {
    slot.respawn_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(p.respawn_delay_s));
    log_.event("respawning " + p.label + " in " + std::to_string(p.respawn_delay_s).substr(0, 5) + " s");
    return;
  }
  if (!ok_exit) request_stop(p.label + " failed (" + describe_status(status) + ") and does not respawn", true);
}

void Supervisor::stop_slot(Slot& slot) {
  const Process& p = *slot.process;
  slot.respawn_at.reset();
  if (slot.pid < 0) return;
  if (!hurry_) {
    std::vector<std::string> nodes;
    if (p.kind == ProcessKind::Node && p.lifecycle_driven) {
      if (!p.full_node_name.empty()) nodes.push_back(p.full_node_name);
    } else if (p.kind == ProcessKind::Container) {
      nodes.assign(slot.loaded.rbegin(), slot.loaded.rend());
    }
    for (const std::string& node : nodes) {
      const std::string error = control_.shut_down(p, node, options_.transition_timeout);
      if (error.empty()) {
        log_.event("finalized " + node);
      } else {
        log_.event("lifecycle shutdown of " + node + " failed: " + error);
        slot.clean = false;
      }
      reap();
      if (slot.pid < 0) return;
    }
  }
  slot.sent_term = true;
  ::kill(-slot.pgid, hurry_ ? SIGKILL : SIGTERM);
  if (hurry_) slot.sent_kill = true;
  log_.event(std::string(hurry_ ? "SIGKILL " : "SIGTERM ") + p.label + " (process group " + std::to_string(slot.pgid) + ")");
  const auto deadline = Clock::now() + options_.shutdown_timeout;
  while (slot.pid >= 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || (hurry_ && !slot.sent_kill)) {
      if (slot.sent_kill) break;
      ::kill(-slot.pgid, SIGKILL);
      slot.sent_kill = true;
      slot.clean = false;
      log_.event("SIGKILL " + p.label + ": still running " +
                 std::to_string(options_.shutdown_timeout.count()) + " ms after SIGTERM");
      const auto kill_deadline = Clock::now() + std::chrono::seconds(2);
      while (slot.pid >= 0 && Clock::now() < kill_deadline) poll(std::chrono::milliseconds(20));
      break;
    }
    poll(std::min(left, std::chrono::milliseconds(50)));
  }
}

int Supervisor::run() {
  log_.write(describe(description_));
  log_.event("log directory " + log_.dir());
  for (auto& slot : slots_) {
    poll(std::chrono::milliseconds(0));
    if (stopping_) break;
    try {
      start(*slot);
    } catch (const std::exception& e) {
      request_stop("cannot start " + slot->process->label + ": " + e.what(), true);
      break;
    }
    if (slot->process->kind == ProcessKind::Container && !load_composables(*slot)) {
      request_stop("container " + slot->process->label + " did not load its nodes", true);
      break;
    }
  }
  while (!stopping_) {
    auto next = Clock::now() + std::chrono::seconds(1);
    bool anything = false;
    for (auto& slot : slots_) {
      if (slot->pid >= 0) anything = true;
      if (slot->respawn_at) {
        anything = true;
        next = std::min(next, *slot->respawn_at);
      }
    }
    if (!anything) {
      log_.event("every process has finished");
      break;
    }
    poll(std::chrono::duration_cast<std::chrono::milliseconds>(next - Clock::now()) + std::chrono::milliseconds(1));
    if (stopping_) break;
    for (auto& slot : slots_) {
      if (slot->respawn_at && Clock::now() >= *slot->respawn_at && !stopping_) {
        try {
          start(*slot);
        } catch (const std::exception& e) {
          request_stop("cannot respawn " + slot->process->label + ": " + e.what(), true);
          break;
        }
        if (slot->process->kind == ProcessKind::Container && !load_composables(*slot)) {
          request_stop("respawned container " + slot->process->label + " did not load its nodes", true);
          break;
        }
      }
    }
  }
  stopping_ = true;
  for (auto it = slots_.rbegin(); it != slots_.rend(); ++it) stop_slot(**it);
  // Anything else still in our groups or re-parented to us (the subreaper) goes now.
  for (auto& slot : slots_) {
    if (slot->pgid > 0) ::kill(-slot->pgid, SIGKILL);
  }
  reap();
  pump_->drain(std::chrono::seconds(2));
  const bool clean = std::all_of(slots_.begin(), slots_.end(), [](const auto& s) { return s->clean; });
  const int code = (failed_ || !clean) ? 1 : 0;
  log_.event(std::string("done: ") + (code == 0 ? "clean shutdown" : "shutdown with errors (exit 1)"));
  return code;
}

}  // namespace ddc::launch
