#pragma once
/// @file The controller's side of the richer initial state (StateLayout): it keeps the last K
/// commands sent and the last M speeds measured, and builds i_t exactly as make_windows builds
/// it from the stream rows, so the network sees at run time what it was trained on.

#include <span>
#include <vector>

#include "ddc/ddcnet/network.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::ddcnet {

class StateHistory {
 public:
  /// `initial_command_deg` stands for commands sent before the first push() (the foot's
  /// starting command, e.g. 0° = off the pedal). Throws DdcNetError on a negative count or a
  /// non-finite initial command.
  explicit StateHistory(const StateLayout& layout, double initial_command_deg = 0);

  /// i_t (layout.state_dim() values, the StateLayout order) for tick t: the measured fields of
  /// `now` (velocity, acceleration, joint angle, joint velocity; its command, target and time
  /// are not used) and the ticks pushed before. History not yet pushed is padded: commands
  /// with the initial command, speeds with the oldest speed known (now's, if none pushed).
  /// The span stays valid until the next call. Allocation-free. Throws DdcNetError on a
  /// non-finite measurement.
  std::span<const double> state(const StreamRow& now);

  /// Records a finished tick: its measured velocity and the command sent at it. Throws
  /// DdcNetError on a non-finite value (the history is left unchanged).
  void push(const StreamRow& row);

  /// Forgets every pushed tick; `initial_command_deg` as in the constructor.
  void reset(double initial_command_deg = 0);

  const StateLayout& layout() const { return layout_; }
  /// Ticks pushed since construction or reset().
  long pushed() const { return pushed_; }

 private:
  StateLayout layout_;
  double initial_command_deg_ = 0;
  std::vector<double> commands_deg_;  // K, newest first
  std::vector<double> speeds_kmh_;    // M, newest first
  std::vector<double> state_;         // 4 + K + M
  long pushed_ = 0;
};

}  // namespace ddc::ddcnet
