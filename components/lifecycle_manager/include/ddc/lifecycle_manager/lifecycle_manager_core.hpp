#pragma once
/// @file
/// The lifecycle manager's logic without DDS (nav2's lifecycle_manager, plus restoring a
/// respawned node with its run-time parameters):
///  - Sequencer: startup / pause / resume / reset / shutdown of an ordered list of nodes over a
///    NodeDriver (the DDS driver calls `<node>/change_state`; tests use a fake);
///  - BondMonitor: heartbeats in, "silent", "back", "respawned" out (time injected);
///  - RuntimeParameters: per node, every parameter changed at run time (from parameter_events).

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/core/lifecycle.hpp"
#include "ddc/core/parameters.hpp"

namespace ddc::lifecycle_manager {

using core::State;
using core::Transition;

/// One transition's outcome as the node reported it.
struct TransitionOutcome {
  bool success = false;
  State state = State::Unknown;  ///< the node's primary state afterwards (Unknown: no answer)
  std::string reason;            ///< the node's reason (or the call's error) when !success
};

/// How the manager reaches the managed nodes. Calls block; they may throw nothing.
class NodeDriver {
 public:
  virtual ~NodeDriver() = default;
  /// The node's current primary state, or std::nullopt with @p error set when it cannot be read.
  virtual std::optional<State> get_state(const std::string& node, std::string& error) = 0;
  virtual TransitionOutcome change_state(const std::string& node, Transition transition) = 0;
  /// set_parameters_atomically; "" on success, else the reason.
  virtual std::string set_parameters(const std::string& node, const std::vector<core::Parameter>& parameters) = 0;
};

/// ManageNodes commands (ddc_srvs ManageNodes_Request_Constants).
enum class Command : std::uint8_t { Startup = 0, Pause = 1, Resume = 2, Reset = 3, Shutdown = 4 };
std::string_view label(Command command);
/// @throws std::invalid_argument for an id other than 0..4.
Command command_from_id(std::uint8_t id);

struct CommandResult {
  bool success = true;
  std::string message;      ///< "" on success; else "<node>: <transition> failed: <reason>" (all of them for shutdown)
  std::string failed_node;  ///< the first node that failed, "" on success
};

/// Drives the managed nodes as nav2's lifecycle manager does:
///  - startup: configure every node in order, then activate every node in order;
///  - pause: deactivate in reverse order; resume: activate in order;
///  - reset: deactivate, then clean up, in reverse order;
///  - shutdown: deactivate, clean up, shut down, in reverse order.
/// A node already where a step takes it is skipped (startup after a partial startup goes on
/// from there). Every command but shutdown stops at the first failure and reports that node
/// and its reason; shutdown goes on through every node (a system being shut down must not
/// stay half up) and reports every failure.
class Sequencer {
 public:
  /// @param log called with one line per action ("configuring talker", "talker: inactive").
  Sequencer(std::vector<std::string> node_names, NodeDriver& driver, std::function<void(const std::string&)> log);

  CommandResult run(Command command);
  /// Brings one node from Unconfigured (or wherever it is) to @p target (Unconfigured, Inactive
  /// or Active), in the order configure → activate. Used for a respawned node.
  CommandResult bring_to(const std::string& node, State target);

  /// True after a successful startup or resume, until pause, reset, shutdown or a failed command.
  bool system_active() const { return system_active_; }
  const std::vector<std::string>& node_names() const { return names_; }

 private:
  /// One step over every node (in order or reversed). @return false at the first failure
  /// (unless @p keep_going), with @p result filled.
  bool step_all(Transition transition, bool reverse, bool keep_going, CommandResult& result);
  /// One node's step: skipped when the node is already past it. false with result filled on failure.
  bool step(const std::string& node, Transition transition, CommandResult& result);

  std::vector<std::string> names_;
  NodeDriver& driver_;
  std::function<void(const std::string&)> log_;
  bool system_active_ = false;
};

/// Watches heartbeats (ddc_msgs/Heartbeat on `bond`) of a set of nodes. Time is steady time
/// passed in by the caller.
class BondMonitor {
 public:
  using Clock = std::chrono::steady_clock;

  struct Event {
    enum class Kind : std::uint8_t {
      Silent,     ///< no heartbeat for bond_timeout: the node is presumed dead
      Back,       ///< heartbeats again from the same incarnation (it was only late)
      Respawned,  ///< heartbeats from a new incarnation (after a silence or not)
    };
    Kind kind;
    std::string node;
    std::chrono::nanoseconds silence{0};  ///< Silent: time since the last heartbeat
    State last_state = State::Unknown;    ///< Respawned: the old incarnation's last primary state
    std::uint32_t pid = 0;                ///< Respawned: the new incarnation's pid
  };

  /// @param bond_timeout 0 = never Silent (respawns are still seen).
  BondMonitor(std::vector<std::string> node_names, std::chrono::nanoseconds bond_timeout);

  /// A heartbeat; heartbeats of nodes not watched are ignored. Returns Back or Respawned events.
  std::vector<Event> on_heartbeat(const std::string& node, std::uint64_t incarnation, std::uint32_t pid,
                                  std::uint8_t state_id, Clock::time_point now);
  /// Silent events for nodes whose last heartbeat is older than the bond timeout (once per silence).
  std::vector<Event> check(Clock::time_point now);

  /// True when @p node has heartbeated and is not silent.
  bool alive(const std::string& node) const;
  /// The last primary state @p node reported (Unknown before any heartbeat).
  State last_state(const std::string& node) const;

 private:
  struct Watched {
    std::uint64_t incarnation = 0;  ///< 0: never heard
    std::uint32_t pid = 0;
    State last_primary = State::Unknown;
    Clock::time_point last_seen{};
    bool silent = false;
  };
  std::map<std::string, Watched, std::less<>> nodes_;
  std::chrono::nanoseconds timeout_;
};

/// Every parameter changed at run time, per node, latest value per name, from the
/// `changed_parameters` of parameter_events (declarations — `new_parameters` — are what the
/// files and command line already give a respawned node, so they are not kept).
class RuntimeParameters {
 public:
  void on_changed(const std::string& node, const std::vector<core::Parameter>& changed);
  /// In name order.
  std::vector<core::Parameter> of(const std::string& node) const;

 private:
  std::map<std::string, std::map<std::string, core::ParameterValue>, std::less<>> values_;
};

/// "talker", "/talker", "ns/talker" → "talker", "talker", "ns/talker".
std::string normalized_node_name(std::string_view name);

}  // namespace ddc::lifecycle_manager
