#pragma once
/// @file
/// The time step between control ticks, from the ticks' own time stamps.

#include <optional>
#include <string>
#include <string_view>

namespace ddc::control {

/// dt from successive ControlContext::time_s values. Time is injected: nothing here reads a
/// clock.
class TickInterval {
 public:
  /// @param owner prefix for error messages, e.g. "pid1"
  explicit TickInterval(std::string_view owner) : owner_(owner) {}

  /// Records time_s and returns time_s minus the previous tick's time [s], or nominal_dt_s
  /// on the first tick (after construction or reset()).
  /// @throws ControlError if time_s is not finite or not after the previous tick.
  double advance(double time_s, double nominal_dt_s);

  /// True until the first advance() after construction or reset().
  bool first_tick() const { return !last_time_s_; }
  void reset() { last_time_s_.reset(); }

 private:
  std::string owner_;
  std::optional<double> last_time_s_;
};

}  // namespace ddc::control
