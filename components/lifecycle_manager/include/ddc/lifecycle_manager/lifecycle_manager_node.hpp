#pragma once
/// @file
/// `lifecycle_manager`: nav2's lifecycle manager on this runtime, plus the restore of a
/// respawned node with the parameter values it had at run time.
///
/// Parameters: node_names (order of startup), autostart (configure and activate the manager
/// itself at start, which starts the managed system), bond_timeout_s (wall clock; 0 = no bond),
/// attempt_respawn_reconnection, transition_timeout_s (bound on each call to a managed node).
///
/// Configure creates `<manager>/manage_nodes` (ddc_srvs ManageNodes: startup, pause, resume,
/// reset, shutdown) and `<manager>/is_active` (Trigger: success = the managed system is up and
/// every bond holds) and starts watching `bond`, `parameter_events` and every managed node's
/// `transition_event`; activate runs startup. A node silent for bond_timeout_s is an ERROR on
/// `diagnostics` naming it; when it heartbeats again from a new incarnation (respawned, with or
/// without a silence before), the manager sets the parameters changed at run time on the old
/// incarnation, then configures and activates it back to the state the old one had. Arming
/// the controller again is left to a human.
///
/// Threads: calls to managed nodes run one at a time on the manager's worker thread (a startup
/// and a restore never interleave); heartbeats and events are taken on DDS threads; a monitor
/// thread checks the bonds, so a long startup never delays the detection of a dead node.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/runtime/node.hpp"
#include "ddc/lifecycle_manager/lifecycle_manager_core.hpp"

namespace ddc::lifecycle_manager {

class LifecycleManagerNode : public core::Node {
 public:
  LifecycleManagerNode(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~LifecycleManagerNode() override;

  CallbackReturn on_configure(State previous) override;
  CallbackReturn on_activate(State previous) override;
  CallbackReturn on_deactivate(State previous) override;
  CallbackReturn on_cleanup(State previous) override;
  CallbackReturn on_shutdown(State previous) override;

 private:
  class DdsDriver;
  struct Job {
    std::function<void()> run;
  };

  /// Queues @p job on the worker thread.
  void post(std::function<void()> job);
  /// Runs @p command on the worker thread and waits for its result.
  CommandResult run_command(Command command);
  void restore(const std::string& node, State old_state, std::uint32_t pid);
  void handle(const std::vector<BondMonitor::Event>& events);
  /// Sets or clears (empty @p text) the problem of @p node, and republishes diagnostics.
  void set_problem(const std::string& node, std::string text);
  void update_diagnostics();
  void teardown();

  std::vector<std::string> node_names_;
  bool attempt_respawn_reconnection_ = true;
  std::chrono::nanoseconds bond_timeout_{0};
  std::chrono::nanoseconds transition_timeout_{0};

  std::mutex mutex_;  // guards everything below up to the threads
  std::optional<BondMonitor> bonds_;
  RuntimeParameters runtime_parameters_;
  std::map<std::string, std::string> problems_;  ///< node → what is wrong with it
  std::map<std::string, State> expected_;        ///< node → where the last command left it
  bool watching_ = false;                         ///< restores happen only while active
  bool system_active_ = false;
  std::deque<Job> jobs_;
  std::condition_variable_any jobs_changed_;

  std::unique_ptr<DdsDriver> driver_;
  std::unique_ptr<Sequencer> sequencer_;
  std::vector<std::shared_ptr<void>> endpoints_;  ///< services and subscriptions
  std::jthread worker_;
  std::jthread monitor_;
};

}  // namespace ddc::lifecycle_manager
