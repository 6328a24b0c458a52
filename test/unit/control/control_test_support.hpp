#pragma once
// Helpers shared by the control unit tests: driving a controller at the 5 Hz control rate
// and reading the message of an expected ControlError.

#include <array>
#include <string>

#include "ddc/control/controller.hpp"

namespace ddc::control::test {

inline constexpr double kPeriodS = 0.2;  // t_interval, DESIGN §5
// Tolerance on hand-computed values: slack only for the rounding of dt = t_k − t_{k−1}.
inline constexpr double kExactTol = 1e-12;

/// Feeds a controller one tick at a time at kPeriodS spacing from t = 0, passing back the
/// previous output as ctx.last_command_deg (as the controller node does).
class Ticker {
 public:
  explicit Ticker(Controller& controller) : controller_(controller) {}

  double step(double speed_kmh, double target_kmh, double accel_mps2 = 0.0) {
    return step_at(kPeriodS * static_cast<double>(tick_), speed_kmh, target_kmh, accel_mps2);
  }

  double step_at(double time_s, double speed_kmh, double target_kmh, double accel_mps2 = 0.0) {
    target_[0] = target_kmh;
    ControlContext ctx;
    ctx.time_s = time_s;
    ctx.state.speed_kmh = speed_kmh;
    ctx.state.accel_mps2 = accel_mps2;
    ctx.target_kmh = target_;
    ctx.last_command_deg = last_command_deg_;
    last_command_deg_ = controller_.step(ctx);
    ++tick_;
    return last_command_deg_;
  }

  /// Restarts the tick clock at t = 0 (call with Controller::reset()).
  void restart() { tick_ = 0; }

 private:
  Controller& controller_;
  std::array<double, 1> target_{};
  int tick_ = 0;
  double last_command_deg_ = 0.0;
};

/// The what() of the ControlError that f throws, or a marker when it throws nothing.
template <typename F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const ControlError& e) {
    return e.what();
  }
  return "<no ControlError thrown>";
}

}  // namespace ddc::control::test
