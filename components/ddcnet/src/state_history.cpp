#include "ddc/ddcnet/state_history.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace ddc::ddcnet {
namespace {

void require_finite(double value, const char* name) {
  if (!std::isfinite(value)) {
    std::ostringstream message;
    message << "state history: " << name << " = " << value << ": must be finite";
    throw DdcNetError(message.str());
  }
}

// Newest first: shift every entry one older and put `value` in front.
void shift_in(std::vector<double>& history, double value) {
  if (history.empty()) return;
  std::copy_backward(history.begin(), history.end() - 1, history.end());
  history.front() = value;
}

}  // namespace

StateHistory::StateHistory(const StateLayout& layout, double initial_command_deg)
    : layout_(layout) {
  if (layout.past_commands < 0 || layout.past_speeds < 0) {
    throw DdcNetError("state history: past_commands = " + std::to_string(layout.past_commands) +
                      ", past_speeds = " + std::to_string(layout.past_speeds) + ": must be >= 0");
  }
  commands_deg_.resize(static_cast<std::size_t>(layout.past_commands));
  speeds_kmh_.resize(static_cast<std::size_t>(layout.past_speeds));
  state_.resize(static_cast<std::size_t>(layout.state_dim()));
  reset(initial_command_deg);
}

void StateHistory::reset(double initial_command_deg) {
  require_finite(initial_command_deg, "initial_command_deg");
  initial_command_deg_ = initial_command_deg;
  pushed_ = 0;
}

std::span<const double> StateHistory::state(const StreamRow& now) {
  require_finite(now.velocity_kmh, "velocity_kmh");
  require_finite(now.acceleration_mps2, "acceleration_mps2");
  require_finite(now.joint_angle_deg, "joint_angle_deg");
  require_finite(now.joint_velocity_dps, "joint_velocity_dps");
  state_[0] = now.velocity_kmh;
  state_[1] = now.acceleration_mps2;
  state_[2] = now.joint_angle_deg;
  state_[3] = now.joint_velocity_dps;
  auto out = state_.begin() + kMeasuredStateDim;
  const auto known = static_cast<std::size_t>(pushed_);
  for (std::size_t j = 0; j < commands_deg_.size(); ++j)
    *out++ = j < known ? commands_deg_[j] : initial_command_deg_;
  for (std::size_t j = 0; j < speeds_kmh_.size(); ++j) {
    if (known == 0) {
      *out++ = now.velocity_kmh;
    } else {
      *out++ = speeds_kmh_[std::min(j, std::min(known, speeds_kmh_.size()) - 1)];
    }
  }
  return state_;
}

void StateHistory::push(const StreamRow& row) {
  require_finite(row.velocity_kmh, "velocity_kmh");
  require_finite(row.command_deg, "command_deg");
  shift_in(commands_deg_, row.command_deg);
  shift_in(speeds_kmh_, row.velocity_kmh);
  ++pushed_;
}

}  // namespace ddc::ddcnet
