#include "ddc/lifecycle_manager/lifecycle_manager_core.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace ddc::lifecycle_manager {

namespace {

/// The transition that does @p step from @p state, std::nullopt when the node is already past
/// it (skip), or throws std::runtime_error when the step is impossible from there.
std::optional<Transition> transition_for(Transition step, State state) {
  const auto impossible = [&] {
    return std::runtime_error("cannot " + std::string(core::label(step)) + " from state " +
                              std::string(core::label(state)));
  };
  switch (step) {
    case Transition::Configure:
      if (state == State::Unconfigured) return Transition::Configure;
      if (state == State::Inactive || state == State::Active) return std::nullopt;
      throw impossible();
    case Transition::Activate:
      if (state == State::Inactive) return Transition::Activate;
      if (state == State::Active) return std::nullopt;
      throw impossible();
    case Transition::Deactivate:
      if (state == State::Active) return Transition::Deactivate;
      if (state == State::Inactive || state == State::Unconfigured || state == State::Finalized) return std::nullopt;
      throw impossible();
    case Transition::Cleanup:
      if (state == State::Inactive) return Transition::Cleanup;
      if (state == State::Unconfigured || state == State::Finalized) return std::nullopt;
      throw impossible();
    default:  // any shutdown: from the state the node is in
      if (state == State::Unconfigured) return Transition::UnconfiguredShutdown;
      if (state == State::Inactive) return Transition::InactiveShutdown;
      if (state == State::Active) return Transition::ActiveShutdown;
      if (state == State::Finalized) return std::nullopt;
      throw impossible();
  }
}

}  // namespace

std::string_view label(Command command) {
  switch (command) {
    case Command::Startup: return "startup";
    case Command::Pause: return "pause";
    case Command::Resume: return "resume";
    case Command::Reset: return "reset";
    case Command::Shutdown: return "shutdown";
  }
  return "unknown";
}

Command command_from_id(std::uint8_t id) {
  if (id > static_cast<std::uint8_t>(Command::Shutdown)) {
    throw std::invalid_argument("unknown manage_nodes command " + std::to_string(id) +
                                " (0 startup, 1 pause, 2 resume, 3 reset, 4 shutdown)");
  }
  return static_cast<Command>(id);
}

Sequencer::Sequencer(std::vector<std::string> node_names, NodeDriver& driver,
                     std::function<void(const std::string&)> log)
    : names_(std::move(node_names)), driver_(driver), log_(std::move(log)) {
  for (std::string& n : names_) n = normalized_node_name(n);
}

CommandResult Sequencer::run(Command command) {
  CommandResult result;
  log_(std::string(label(command)) + " of " + std::to_string(names_.size()) + " node(s)");
  switch (command) {
    case Command::Startup:
      system_active_ = step_all(Transition::Configure, false, false, result) &&
                       step_all(Transition::Activate, false, false, result);
      break;
    case Command::Resume:
      system_active_ = step_all(Transition::Activate, false, false, result);
      break;
    case Command::Pause:
      system_active_ = false;
      step_all(Transition::Deactivate, true, false, result);
      break;
    case Command::Reset:
      system_active_ = false;
      step_all(Transition::Deactivate, true, false, result) && step_all(Transition::Cleanup, true, false, result);
      break;
    case Command::Shutdown:
      system_active_ = false;
      step_all(Transition::Deactivate, true, true, result);
      step_all(Transition::Cleanup, true, true, result);
      step_all(Transition::UnconfiguredShutdown, true, true, result);
      break;
  }
  log_(std::string(label(command)) + (result.success ? " done" : " failed: " + result.message));
  return result;
}

CommandResult Sequencer::bring_to(const std::string& node, State target) {
  CommandResult result;
  if (target == State::Inactive || target == State::Active) {
    if (!step(node, Transition::Configure, result)) return result;
  }
  if (target == State::Active) step(node, Transition::Activate, result);
  return result;
}

bool Sequencer::step_all(Transition transition, bool reverse, bool keep_going, CommandResult& result) {
  bool all = true;
  const auto visit = [&](const std::string& node) {
    if (!step(node, transition, result)) {
      all = false;
      return keep_going;
    }
    return true;
  };
  if (reverse) {
    for (auto it = names_.rbegin(); it != names_.rend(); ++it) {
      if (!visit(*it)) break;
    }
  } else {
    for (const std::string& node : names_) {
      if (!visit(node)) break;
    }
  }
  return all;
}

bool Sequencer::step(const std::string& node, Transition transition, CommandResult& result) {
  const std::string what =
      transition == Transition::UnconfiguredShutdown ? "shutdown" : std::string(core::label(transition));
  auto fail = [&](const std::string& reason) {
    const std::string text = "node '" + node + "' failed to " + what + ": " + reason;
    log_(text);
    if (result.success) {
      result.success = false;
      result.failed_node = node;
      result.message = text;
    } else {
      result.message += "; " + text;
    }
    return false;
  };
  std::string error;
  const std::optional<State> state = driver_.get_state(node, error);
  if (!state) return fail("cannot read its state: " + error);
  std::optional<Transition> t;
  try {
    t = transition_for(transition, *state);
  } catch (const std::runtime_error& e) {
    return fail(e.what());
  }
  if (!t) return true;  // already there
  log_(what + " " + node);
  const TransitionOutcome outcome = driver_.change_state(node, *t);
  if (!outcome.success) return fail(outcome.reason.empty() ? "no reason given" : outcome.reason);
  log_(node + ": " + what + " done, now " + std::string(core::label(outcome.state)));
  return true;
}

BondMonitor::BondMonitor(std::vector<std::string> node_names, std::chrono::nanoseconds bond_timeout)
    : timeout_(bond_timeout) {
  for (const std::string& n : node_names) nodes_[normalized_node_name(n)];
}

std::vector<BondMonitor::Event> BondMonitor::on_heartbeat(const std::string& node, std::uint64_t incarnation,
                                                          std::uint32_t pid, std::uint8_t state_id,
                                                          Clock::time_point now) {
  std::vector<Event> events;
  const auto it = nodes_.find(normalized_node_name(node));
  if (it == nodes_.end()) return events;
  Watched& w = it->second;
  const auto state = static_cast<State>(state_id);
  if (w.incarnation != 0 && incarnation != w.incarnation) {
    Event e{Event::Kind::Respawned, it->first};
    e.last_state = w.last_primary;
    e.pid = pid;
    events.push_back(e);
    w.last_primary = State::Unknown;
  } else if (w.silent) {
    events.push_back(Event{Event::Kind::Back, it->first});
  }
  w.incarnation = incarnation;
  w.pid = pid;
  w.last_seen = now;
  w.silent = false;
  if (core::is_primary(state)) w.last_primary = state;
  return events;
}

std::vector<BondMonitor::Event> BondMonitor::check(Clock::time_point now) {
  std::vector<Event> events;
  if (timeout_.count() <= 0) return events;
  for (auto& [name, w] : nodes_) {
    if (w.incarnation == 0 || w.silent) continue;
    const auto silence = now - w.last_seen;
    if (silence > timeout_) {
      w.silent = true;
      Event e{Event::Kind::Silent, name};
      e.silence = std::chrono::duration_cast<std::chrono::nanoseconds>(silence);
      events.push_back(e);
    }
  }
  return events;
}

bool BondMonitor::alive(const std::string& node) const {
  const auto it = nodes_.find(normalized_node_name(node));
  return it != nodes_.end() && it->second.incarnation != 0 && !it->second.silent;
}

State BondMonitor::last_state(const std::string& node) const {
  const auto it = nodes_.find(normalized_node_name(node));
  return it == nodes_.end() ? State::Unknown : it->second.last_primary;
}

void RuntimeParameters::on_changed(const std::string& node, const std::vector<core::Parameter>& changed) {
  auto& values = values_[normalized_node_name(node)];
  for (const core::Parameter& p : changed) values[p.name] = p.value;
}

std::vector<core::Parameter> RuntimeParameters::of(const std::string& node) const {
  std::vector<core::Parameter> out;
  const auto it = values_.find(normalized_node_name(node));
  if (it == values_.end()) return out;
  for (const auto& [name, value] : it->second) out.push_back(core::Parameter{name, value});
  return out;
}

std::string normalized_node_name(std::string_view name) {
  while (name.starts_with('/')) name.remove_prefix(1);
  while (name.ends_with('/')) name.remove_suffix(1);
  return std::string(name);
}

}  // namespace ddc::lifecycle_manager
