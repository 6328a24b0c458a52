#include "ddc/controller/target_profile.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "ddc/control/controller.hpp"

namespace ddc::controller {
namespace {

const char* profile_name(TargetProfile::Kind kind) {
  switch (kind) {
    case TargetProfile::Kind::kConstant:
      return "PROFILE_CONSTANT";
    case TargetProfile::Kind::kSteps:
      return "PROFILE_STEPS";
    case TargetProfile::Kind::kRamp:
      return "PROFILE_RAMP";
    case TargetProfile::Kind::kMinJerkStop:
      return "PROFILE_MIN_JERK_STOP";
  }
  return "?";
}

[[noreturn]] void fail(TargetProfile::Kind kind, const std::string& what) {
  throw control::ControlError(std::string("target ") + profile_name(kind) + ": " + what);
}

std::string text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}

void require_count(TargetProfile::Kind kind, std::span<const double> values, std::size_t count) {
  if (values.size() != count) {
    fail(kind, "needs " + std::to_string(count) + " values, got " + std::to_string(values.size()));
  }
}

void require_speed(TargetProfile::Kind kind, std::size_t index, double speed_kmh, double max_kmh) {
  if (!(speed_kmh >= 0.0 && speed_kmh <= max_kmh)) {
    fail(kind, "values[" + std::to_string(index) + "] = " + text(speed_kmh) +
                   " km/h: must be in [0, " + text(max_kmh) + "] km/h");
  }
}

}  // namespace

double min_jerk_blend(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

TargetProfile TargetProfile::constant(double speed_kmh, double max_kmh) {
  require_speed(Kind::kConstant, 0, speed_kmh, max_kmh);
  return TargetProfile(Kind::kConstant, {speed_kmh}, 0.0, speed_kmh);
}

TargetProfile TargetProfile::from_message(std::uint8_t profile, std::span<const double> values,
                                          double start_s, double current_kmh, double max_kmh) {
  if (profile > static_cast<std::uint8_t>(Kind::kMinJerkStop)) {
    throw control::ControlError("target: unknown profile " + std::to_string(profile) +
                                " (0 constant, 1 steps, 2 ramp, 3 min-jerk stop)");
  }
  const Kind kind = static_cast<Kind>(profile);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) fail(kind, "values[" + std::to_string(i) + "] is not finite");
  }
  if (!std::isfinite(start_s)) fail(kind, "stamp is not finite");
  std::vector<double> copy(values.begin(), values.end());
  switch (kind) {
    case Kind::kConstant:
      require_count(kind, values, 1);
      require_speed(kind, 0, values[0], max_kmh);
      return TargetProfile(kind, std::move(copy), start_s, values[0]);
    case Kind::kSteps: {
      if (values.empty() || values.size() % 2 != 0) {
        fail(kind, "needs [t0_s, speed0_kmh, t1_s, speed1_kmh, ...], got " +
                       std::to_string(values.size()) + " values");
      }
      for (std::size_t i = 0; i < values.size(); i += 2) {
        if (values[i] < 0.0) {
          fail(kind, "values[" + std::to_string(i) + "] = " + text(values[i]) + " s: must be >= 0");
        }
        if (i > 0 && !(values[i] > values[i - 2])) {
          fail(kind, "values[" + std::to_string(i) + "] = " + text(values[i]) +
                         " s: step times must increase");
        }
        require_speed(kind, i + 1, values[i + 1], max_kmh);
      }
      // Before t0 the target in force when the message came holds (clamped into the range).
      return TargetProfile(kind, std::move(copy), start_s, std::clamp(current_kmh, 0.0, max_kmh));
    }
    case Kind::kRamp:
      require_count(kind, values, 3);
      require_speed(kind, 0, values[0], max_kmh);
      require_speed(kind, 1, values[1], max_kmh);
      if (values[2] < 0.0) fail(kind, "values[2] = " + text(values[2]) + " s: duration must be >= 0");
      return TargetProfile(kind, std::move(copy), start_s, values[0]);
    case Kind::kMinJerkStop:
      require_count(kind, values, 1);
      if (!(values[0] > 0.0)) fail(kind, "values[0] = " + text(values[0]) + " s: duration must be > 0");
      return TargetProfile(kind, std::move(copy), start_s, std::clamp(current_kmh, 0.0, max_kmh));
  }
  fail(kind, "unknown profile");
}

double TargetProfile::at(double time_s) const {
  const double t = time_s - start_s_;
  switch (kind_) {
    case Kind::kConstant:
      return values_[0];
    case Kind::kSteps: {
      double value = initial_kmh_;
      for (std::size_t i = 0; i < values_.size() && values_[i] <= t; i += 2) value = values_[i + 1];
      return value;
    }
    case Kind::kRamp: {
      const double from = values_[0], to = values_[1], duration = values_[2];
      if (t <= 0.0) return duration > 0.0 || t < 0.0 ? from : to;
      if (t >= duration) return to;
      return from + (to - from) * (t / duration);
    }
    case Kind::kMinJerkStop:
      return initial_kmh_ * (1.0 - min_jerk_blend(t / values_[0]));
  }
  return initial_kmh_;
}

void TargetProfile::sample(double first_s, double step_s, std::span<double> out) const {
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = at(first_s + static_cast<double>(k) * step_s);
}

}  // namespace ddc::controller
