#pragma once
/// @file
/// Runs a LaunchDescription: starts every process in file order, pipes its output through the
/// launcher (prefixed on the screen, always into its log file), respawns what asks for it, and
/// shuts everything down in reverse order. No DDS in here: lifecycle and container calls go
/// through the NodeControl interface, which ddc_launch implements on the runtime.
///
/// Process hygiene: each child runs in its own process group (a terminal's Ctrl-C reaches only
/// the launcher, which then shuts the children down in order), with PR_SET_PDEATHSIG = SIGTERM
/// (forked from the main thread only: the death signal follows the thread that forked), and the
/// launcher is a child subreaper, so orphaned grandchildren are reaped here and killed with their
/// group. The caller must block SIGINT, SIGTERM and SIGCHLD in every thread before creating any
/// (block_launcher_signals()): the supervisor takes them with sigtimedwait.

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ddc/launch/description.hpp"

namespace ddc::launch {

/// Blocks SIGINT, SIGTERM and SIGCHLD in the calling thread (and the threads it creates later)
/// and ignores SIGPIPE. Call first thing in main().
void block_launcher_signals();

/// Serialised line output on the launcher's stdout, shared by the output thread and the
/// launcher's own messages.
class Console {
 public:
  void line(const std::string& text);

 private:
  std::mutex mutex_;
};

/// launch.log of a run directory, with every line also echoed on the console as
/// "[ddc_launch] ...".
class RunLog {
 public:
  /// Creates @p dir (and parents) and opens dir/launch.log. @throws std::runtime_error.
  RunLog(std::string dir, Console& console);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  const std::string& dir() const { return dir_; }
  /// A timestamped event line (UTC), to launch.log and the console.
  void event(const std::string& text);
  /// Raw text to launch.log only (the resolved description).
  void write(const std::string& text);

 private:
  std::string dir_;
  Console& console_;
  int fd_ = -1;
  std::mutex mutex_;
};

/// The run directory: $DDC_LOG_DIR/<UTC time>-<pid> when DDC_LOG_DIR is set, else
/// log/launch/<UTC time>-<pid>; `latest` beside it is (re)pointed at it.
std::string make_default_run_dir();

/// "exit code 3", "killed by signal 9 (Killed)" for a waitpid() status.
std::string describe_status(int status);

/// The file name of a label's log: '/' becomes '.', so "ns/talker" → "ns.talker.log".
std::string log_file_name(const std::string& label);

/// The lifecycle and container side of the launcher (DDS, in ddc_launch).
class NodeControl {
 public:
  virtual ~NodeControl() = default;
  /// Drives @p node_name (served by @p process) down: deactivate if active, cleanup if inactive,
  /// then shutdown, each call bounded by @p timeout. Returns "" when the node ends finalized (or
  /// was already), else what went wrong.
  virtual std::string shut_down(const Process& process, const std::string& node_name,
                                std::chrono::milliseconds timeout) = 0;
  /// Loads @p node into @p container through `<container>/_container/load_node`, waiting up to
  /// @p timeout for the service. Returns the full node name. @throws std::runtime_error with the
  /// container's error message.
  virtual std::string load(const Process& container, const ComposableNode& node, std::chrono::milliseconds timeout) = 0;
};

struct SupervisorOptions {
  /// After SIGTERM to a process group, how long before SIGKILL.
  std::chrono::milliseconds shutdown_timeout{5000};
  /// Bound of each lifecycle call at shutdown.
  std::chrono::milliseconds transition_timeout{5000};
  /// Bound for a container's load_node service to appear and answer.
  std::chrono::milliseconds load_timeout{30000};
};

/// The human-readable resolved set: every process with command line, environment changes,
/// parameters, respawn and output (what --dry-run prints and launch.log starts with).
std::string describe(const LaunchDescription& description);
/// One line per node: name, exec (or plugin), container ("-" for a process of its own).
std::string list_nodes(const LaunchDescription& description);
/// `argv` as one shell-quoted line.
std::string shell_join(const std::vector<std::string>& argv);

class Supervisor {
 public:
  Supervisor(const LaunchDescription& description, NodeControl& control, RunLog& log, Console& console,
             SupervisorOptions options);
  /// Kills (SIGKILL) every process group still alive and reaps them.
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts everything, supervises until SIGINT/SIGTERM, until a process that does not respawn
  /// fails (non-zero exit or killed by a signal; a zero exit is a finished job, logged), or until
  /// nothing is left running, then shuts down in reverse order. Returns the exit code: 0 when
  /// nothing failed and every process went down cleanly (exit 0 or our SIGTERM, no SIGKILL, every
  /// lifecycle transition succeeded), else 1.
  int run();

 private:
  struct Slot;
  class OutputPump;
  void start(Slot& slot);
  bool load_composables(Slot& slot);
  /// Waits up to @p timeout for a signal; reaps children. Returns false when a stop was requested.
  void poll(std::chrono::milliseconds timeout);
  void reap();
  void on_exit(Slot& slot, int status);
  void stop_slot(Slot& slot);
  void request_stop(const std::string& why, bool failure);

  const LaunchDescription& description_;
  NodeControl& control_;
  RunLog& log_;
  Console& console_;
  SupervisorOptions options_;
  std::vector<std::unique_ptr<Slot>> slots_;
  std::unique_ptr<OutputPump> pump_;
  bool stopping_ = false;
  bool hurry_ = false;  ///< a second SIGINT/SIGTERM while stopping: SIGKILL what is left
  bool failed_ = false;
};

}  // namespace ddc::launch
