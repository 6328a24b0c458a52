#include "ddc/plant_sim/sim_pacer.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace ddc::plant_sim {
namespace {

/// A period counts as a whole number of steps within this relative tolerance (0.002 s / 0.001 s
/// is 1.9999999999999998 in binary floating point).
constexpr double kWholeStepTolerance = 1e-9;

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void require_positive(double v, std::string_view what) {
  if (!std::isfinite(v) || v <= 0) {
    throw SimConfigError(std::string(what) + " = " + number(v) + ": must be finite and > 0");
  }
}

}  // namespace

std::uint64_t steps_per_period(double rate_hz, double dt_s, std::string_view parameter) {
  require_positive(rate_hz, parameter);
  require_positive(dt_s, "sim.dt");
  const double steps = 1.0 / (rate_hz * dt_s);
  const double whole = std::round(steps);
  if (whole < 1 || std::abs(steps - whole) > kWholeStepTolerance * whole) {
    throw SimConfigError(std::string(parameter) + " = " + number(rate_hz) + ": its period " + number(1.0 / rate_hz) +
                         " s is not a whole number of plant steps (sim.dt = " + number(dt_s) + " s)");
  }
  return static_cast<std::uint64_t>(whole);
}

SimPacer::SimPacer(double dt_s, double real_time_factor) : dt_s_(dt_s), factor_(real_time_factor) {
  require_positive(dt_s, "sim.dt");
  require_positive(real_time_factor, "real_time_factor");
  dt_ns_ = std::llround(dt_s * 1e9);
  if (dt_ns_ < 1) throw SimConfigError("sim.dt = " + number(dt_s) + ": must be at least 1 ns");
}

void SimPacer::start(Nanos wall_now, std::uint64_t steps_done) {
  anchor_wall_ = wall_now;
  anchor_steps_ = steps_done;
}

std::uint64_t SimPacer::target_steps(Nanos wall_now) const {
  const auto elapsed_ns = (wall_now - anchor_wall_).count();
  if (elapsed_ns <= 0) return anchor_steps_;
  // In whole nanoseconds, so a wall time that is an exact multiple of dt / factor owes exactly
  // that many steps (0.5 s / 0.001 s is 499.99… in binary seconds). long double: 1e13 ns
  // (almost 3 h) × 1000 still has integer resolution.
  const long double owed = static_cast<long double>(elapsed_ns) * static_cast<long double>(factor_) /
                           static_cast<long double>(dt_ns_);
  return anchor_steps_ + static_cast<std::uint64_t>(std::floor(owed));
}

std::uint64_t SimPacer::steps_owed(Nanos wall_now, std::uint64_t steps_done) const {
  const std::uint64_t target = target_steps(wall_now);
  return target > steps_done ? target - steps_done : 0;
}

Nanos SimPacer::due_time(std::uint64_t step) const {
  if (step <= anchor_steps_) return anchor_wall_;
  const long double wall_ns = static_cast<long double>(step - anchor_steps_) * static_cast<long double>(dt_ns_) /
                              static_cast<long double>(factor_);
  auto due = anchor_wall_ + Nanos(static_cast<std::int64_t>(std::ceil(wall_ns)));
  // Rounding of the two conversions must never make a step due before target_steps says so.
  while (target_steps(due) < step) due += Nanos(1);
  return due;
}

double SimPacer::backlog_s(Nanos wall_now, std::uint64_t steps_done) const {
  const std::uint64_t owed = steps_owed(wall_now, steps_done);
  return static_cast<double>(owed) * dt_s_ / factor_;
}

double SimPacer::limit_backlog(Nanos wall_now, std::uint64_t steps_done, double max_backlog_s) {
  const double behind_s = backlog_s(wall_now, steps_done);
  if (behind_s <= max_backlog_s) return 0.0;
  anchor_wall_ = wall_now - Nanos(std::llround(max_backlog_s * 1e9));
  anchor_steps_ = steps_done;
  return behind_s - max_backlog_s;
}

void RealTimeMeter::reset(Nanos wall_now, double sim_time_s) {
  wall_ = wall_now;
  sim_s_ = sim_time_s;
}

double RealTimeMeter::measure(Nanos wall_now, double sim_time_s) {
  const double wall_s = std::chrono::duration<double>(wall_now - wall_).count();
  const double factor = wall_s > 0 ? (sim_time_s - sim_s_) / wall_s : 0.0;
  reset(wall_now, sim_time_s);
  return factor;
}

}  // namespace ddc::plant_sim
