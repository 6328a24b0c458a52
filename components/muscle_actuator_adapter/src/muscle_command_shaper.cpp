#include "ddc/muscle_actuator_adapter/muscle_command_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace ddc::muscle {
namespace {

std::string number(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

double seconds(Nanos t) { return std::chrono::duration<double>(t).count(); }

}  // namespace

MuscleCommandShaper::MuscleCommandShaper(MuscleCommandMapper mapper, ShaperOptions options)
    : mapper_(std::move(mapper)), options_(std::move(options)) {
  const JointMuscleTable& table = mapper_.table();
  const auto& o = options_;
  if (!(o.joint_min_deg < o.joint_max_deg)) {
    throw ShaperConfigError("joint range [" + number(o.joint_min_deg) + ", " + number(o.joint_max_deg) +
                            "] deg: joint_min_deg must be < joint_max_deg");
  }
  if (o.joint_min_deg < table.min_angle_deg() || o.joint_max_deg > table.max_angle_deg()) {
    throw ShaperConfigError("joint range [" + number(o.joint_min_deg) + ", " + number(o.joint_max_deg) +
                            "] deg: outside the table's range [" + number(table.min_angle_deg()) + ", " +
                            number(table.max_angle_deg()) + "] deg");
  }
  if (!(o.max_rate_dps > 0) || !std::isfinite(o.max_rate_dps)) {
    throw ShaperConfigError("max_rate_dps = " + number(o.max_rate_dps) + ": must be finite and > 0");
  }
  if (o.tension_limit_n.size() != table.muscle_count()) {
    throw ShaperConfigError("tension_limit_n has " + std::to_string(o.tension_limit_n.size()) +
                            " values: the table has " + std::to_string(table.muscle_count()) + " muscles");
  }
  for (std::size_t m = 0; m < o.tension_limit_n.size(); ++m) {
    if (!(o.tension_limit_n[m] > 0) || !std::isfinite(o.tension_limit_n[m])) {
      throw ShaperConfigError("tension_limit_n[" + std::to_string(m) + "] = " + number(o.tension_limit_n[m]) +
                              ": must be finite and > 0");
    }
  }
  if (o.command_timeout <= Nanos::zero()) {
    throw ShaperConfigError("command timeout " + number(seconds(o.command_timeout)) + " s: must be > 0");
  }
  if (o.release_deg && !(std::isfinite(*o.release_deg) && *o.release_deg >= o.joint_min_deg &&
                         *o.release_deg <= o.joint_max_deg)) {
    throw ShaperConfigError("release angle " + number(*o.release_deg) + " deg: must lie in the joint range [" +
                            number(o.joint_min_deg) + ", " + number(o.joint_max_deg) + "]");
  }

  const std::size_t n = table.muscle_count();
  max_slope_m_per_deg_.assign(n, 0.0);
  const auto angles = table.angles_deg();
  for (std::size_t r = 0; r + 1 < angles.size(); ++r) {
    const auto a = table.row_lengths_m(r);
    const auto b = table.row_lengths_m(r + 1);
    for (std::size_t m = 0; m < n; ++m) {
      max_slope_m_per_deg_[m] = std::max(max_slope_m_per_deg_[m], std::abs(b[m] - a[m]) / (angles[r + 1] - angles[r]));
    }
  }
  desired_m_.assign(n, 0.0);
  output_m_.assign(n, 0.0);
  tension_limited_.assign(n, false);
}

void MuscleCommandShaper::reset() {
  target_deg_.reset();
  seed_deg_.reset();
  started_ = false;
  expired_ = false;
  std::fill(tension_limited_.begin(), tension_limited_.end(), false);
}

void MuscleCommandShaper::seed(double joint_deg) {
  if (!started_ && std::isfinite(joint_deg)) seed_deg_ = joint_deg;
}

CommandResult MuscleCommandShaper::set_command(double angle_deg, Nanos stamp, Nanos now) {
  if (now - stamp > options_.command_timeout || !std::isfinite(angle_deg)) {
    return {CommandResult::Verdict::kStale, target_deg_.value_or(output_deg_)};
  }
  const double clamped = std::clamp(angle_deg, options_.joint_min_deg, options_.joint_max_deg);
  target_deg_ = clamped;
  target_stamp_ = stamp;
  expired_ = false;
  return {clamped == angle_deg ? CommandResult::Verdict::kAccepted : CommandResult::Verdict::kClamped, clamped};
}

std::size_t MuscleCommandShaper::tension_limited_count() const {
  return static_cast<std::size_t>(std::count(tension_limited_.begin(), tension_limited_.end(), true));
}

bool MuscleCommandShaper::update(Nanos now, std::span<const double> tension_n, std::span<double> lengths_m) {
  const std::size_t n = muscle_count();
  if (lengths_m.size() != n || (!tension_n.empty() && tension_n.size() != n)) {
    throw std::invalid_argument("MuscleCommandShaper::update: " + std::to_string(lengths_m.size()) + " lengths and " +
                                std::to_string(tension_n.size()) + " tensions for " + std::to_string(n) + " muscles");
  }
  if (!target_deg_) return false;

  if (now - target_stamp_ > options_.command_timeout && !expired_) {
    // The controller went quiet: release the joint if so configured, else stop where we are
    // rather than finish an old move.
    expired_ = true;
    if (options_.release_deg) {
      target_deg_ = *options_.release_deg;
    } else {
      target_deg_ = started_ ? output_deg_ : *target_deg_;
    }
  }

  const bool first = !started_;
  if (first) {
    output_deg_ = std::clamp(seed_deg_.value_or(*target_deg_), options_.joint_min_deg, options_.joint_max_deg);
  }
  const double dt_s = first ? 0.0 : std::max(0.0, seconds(now - last_update_));
  const double max_step_deg = options_.max_rate_dps * dt_s;
  if (!first) output_deg_ += std::clamp(*target_deg_ - output_deg_, -max_step_deg, max_step_deg);
  mapper_.command_lengths_m(output_deg_, desired_m_);

  for (std::size_t m = 0; m < n; ++m) {
    double out = desired_m_[m];
    bool limited = false;
    if (!first) {
      const double previous = output_m_[m];
      if (!tension_n.empty() && tension_n[m] > options_.tension_limit_n[m] && out < previous) {
        out = previous;  // over its limit: may lengthen, must not shorten
        limited = true;
      }
      // A muscle released from the limit catches up no faster than the joint-rate limit would
      // move it, so the release is not a step. (Never binds otherwise: the angle is limited.)
      const double max_step_m = max_slope_m_per_deg_[m] * max_step_deg;
      out = std::clamp(out, previous - max_step_m, previous + max_step_m);
    }
    tension_limited_[m] = limited;
    output_m_[m] = out;
    lengths_m[m] = out;
  }
  started_ = true;
  last_update_ = now;
  return true;
}

}  // namespace ddc::muscle
