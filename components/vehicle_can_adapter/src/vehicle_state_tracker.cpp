#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ddc::vehicle_can_adapter {
namespace {

constexpr double kKmhPerMps = 3.6;

double seconds(Nanos t) { return std::chrono::duration<double>(t).count(); }

std::string format_seconds(Nanos t) {
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << seconds(t) << " s";
  return s.str();
}

}  // namespace

VehicleStateTracker::Tracked VehicleStateTracker::locate(const can::DbcDatabase& db, const std::string& signal,
                                                         const char* option) {
  const can::Message* found = nullptr;
  for (const can::Message& m : db.messages) {
    if (m.find_signal(signal) == nullptr) continue;
    if (found != nullptr) {
      throw TrackerConfigError(std::string(option) + " = '" + signal + "': ambiguous in " + db.source +
                               ", carried by both " + found->name + " and " + m.name);
    }
    found = &m;
  }
  if (found == nullptr) {
    throw TrackerConfigError(std::string(option) + " = '" + signal + "': no message in " + db.source +
                             " has this signal");
  }
  return Tracked{found->id, found->extended, signal};
}

Nanos VehicleStateTracker::dbc_cycle_time(const can::DbcDatabase& db, const Tracked& t) {
  const can::Message* m = db.find_message(t.id, t.extended);
  const std::optional<double> ms = m != nullptr ? db.cycle_time_ms(*m) : std::nullopt;
  // A period of a minute or more is no cyclic message: it would excuse any jump.
  if (!ms || *ms >= 60000) return Nanos::zero();
  return Nanos(std::llround(*ms * 1e6));
}

VehicleStateTracker::VehicleStateTracker(can::DbcCodec codec, TrackerOptions options)
    : codec_(std::move(codec)), options_(std::move(options)) {
  if (options_.stale_timeout <= Nanos::zero()) {
    throw TrackerConfigError("stale timeout " + format_seconds(options_.stale_timeout) + ": must be > 0");
  }
  if (!(options_.accel_filter_tau_s >= 0) || !std::isfinite(options_.accel_filter_tau_s)) {
    throw TrackerConfigError("acceleration filter tau " + std::to_string(options_.accel_filter_tau_s) +
                             " s: must be finite and >= 0");
  }
  if (!std::isfinite(options_.max_speed_kmh) || !std::isfinite(options_.max_accel_mps2) ||
      !(options_.speed_slack_kmh >= 0) || !std::isfinite(options_.speed_slack_kmh)) {
    throw TrackerConfigError("speed plausibility: max_speed_kmh, max_accel_mps2 and speed_slack_kmh must be finite "
                             "(speed_slack_kmh >= 0)");
  }
  if (!std::isfinite(options_.accel_pedal_scale)) {
    throw TrackerConfigError("accelerator pedal scale must be finite");
  }
  speed_ = locate(codec_.database(), options_.speed_signal, "speed_signal");
  speed_frame_period_ = options_.speed_frame_period >= Nanos::zero() ? options_.speed_frame_period
                                                                     : dbc_cycle_time(codec_.database(), speed_);
  pedal_ = locate(codec_.database(), options_.accel_pedal_signal, "accel_pedal_signal");
  torque_ = locate(codec_.database(), options_.motor_torque_signal, "motor_torque_signal");
  start(Nanos::zero());
}

void VehicleStateTracker::start(Nanos now) {
  codec_.reset_sequence();
  counters_ = {};
  dropped_at_last_assess_ = 0;
  started_ = now;
  speed_arrival_.reset();
  pedal_arrival_.reset();
  torque_arrival_.reset();
  previous_speed_time_.reset();
  previous_speed_kmh_ = 0;
  speed_frames_since_accepted_ = 0;
  state_ = {};
  stale_ = false;
}

std::optional<VehicleStateSample> VehicleStateTracker::on_frame(const can::CanFrame& frame, Nanos now) {
  ++counters_.received;
  const bool tracked = carries(speed_, frame) || carries(pedal_, frame) || carries(torque_, frame);
  if (!tracked || frame.rtr || frame.error) {
    ++counters_.ignored;
    return std::nullopt;
  }
  switch (codec_.decode(frame, decoded_)) {
    case can::DecodeStatus::kOk:
      break;
    case can::DecodeStatus::kCounterJump:
      // The frame itself is intact; the gap only says that earlier ones were lost (a frame
      // dropped for its checksum also shows up here, as the codec keeps the last good counter).
      ++counters_.counter_jumps;
      counters_.frames_lost += static_cast<std::uint64_t>(decoded_.counter_gap);
      break;
    case can::DecodeStatus::kChecksumMismatch:
      ++counters_.checksum_errors;
      return std::nullopt;
    case can::DecodeStatus::kCounterRepeated:
      ++counters_.counter_errors;
      return std::nullopt;
    case can::DecodeStatus::kLengthMismatch:
      ++counters_.length_errors;
      return std::nullopt;
    case can::DecodeStatus::kUnknownMessage:
    case can::DecodeStatus::kNotDataFrame:
      ++counters_.ignored;
      return std::nullopt;
  }
  ++counters_.used;

  if (carries(pedal_, frame)) {
    if (const auto v = decoded_.get(pedal_.name)) {
      state_.accel_pedal = *v * options_.accel_pedal_scale;
      pedal_arrival_ = now;
    }
  }
  if (carries(torque_, frame)) {
    if (const auto v = decoded_.get(torque_.name)) {
      state_.motor_torque_nm = *v;
      torque_arrival_ = now;
    }
  }
  if (!carries(speed_, frame)) return std::nullopt;
  const auto speed = decoded_.get(speed_.name);
  if (!speed) return std::nullopt;  // multiplexed out of this frame
  // This frame, and the ones its counter says were lost (dropped ones show there too).
  speed_frames_since_accepted_ += 1 + static_cast<std::uint64_t>(std::max(0, decoded_.counter_gap));
  if (!plausible(*speed, now)) {
    // Not a reading of this car: it neither updates nor refreshes the state (persisting, the
    // speed goes stale and invalid; the pedal and torque of the frame were already taken).
    --counters_.used;
    ++counters_.implausible_speeds;
    return std::nullopt;
  }

  ++counters_.speed_frames;
  speed_frames_since_accepted_ = 0;
  if (stale_) {
    // Resuming after a gap: a derivative across the gap is no acceleration estimate.
    previous_speed_time_.reset();
    state_.accel_mps2 = 0;
    stale_ = false;
  }
  const bool has_timestamp = options_.use_frame_timestamps && frame.timestamp != Nanos::zero();
  update_acceleration(*speed, has_timestamp ? frame.timestamp : now);
  state_.speed_kmh = *speed;
  state_.stamp = now;
  speed_arrival_ = now;
  return sample(now);
}

bool VehicleStateTracker::plausible(double speed_kmh, Nanos now) const {
  if (!std::isfinite(speed_kmh)) return false;
  if (options_.max_speed_kmh > 0 && speed_kmh > options_.max_speed_kmh) return false;
  if (options_.max_accel_mps2 > 0 && speed_arrival_) {
    const double by_frames_s = seconds(speed_frame_period_) * static_cast<double>(speed_frames_since_accepted_);
    const double dt_s = std::max({0.0, seconds(now - *speed_arrival_), by_frames_s});
    const double allowed_kmh = options_.max_accel_mps2 * dt_s * kKmhPerMps + options_.speed_slack_kmh;
    if (std::abs(speed_kmh - state_.speed_kmh) > allowed_kmh) return false;
  }
  return true;
}

void VehicleStateTracker::update_acceleration(double speed_kmh, Nanos sample_time) {
  if (previous_speed_time_) {
    const double dt_s = seconds(sample_time - *previous_speed_time_);
    // A repeated or backwards timestamp carries no rate information; keep the estimate.
    if (dt_s > 0) {
      const double raw_mps2 = (speed_kmh - previous_speed_kmh_) / kKmhPerMps / dt_s;
      // Discrete first-order low-pass with the actual step, so irregular frame spacing is
      // weighted correctly: alpha → 1 for tau → 0 (raw derivative).
      const double alpha = dt_s / (options_.accel_filter_tau_s + dt_s);
      state_.accel_mps2 += alpha * (raw_mps2 - state_.accel_mps2);
    }
  }
  previous_speed_time_ = sample_time;
  previous_speed_kmh_ = speed_kmh;
}

std::optional<VehicleStateSample> VehicleStateTracker::on_tick(Nanos now) {
  const Nanos since = now - speed_arrival_.value_or(started_);
  if (since > options_.stale_timeout) {
    if (!stale_) ++counters_.stale_events;
    stale_ = true;
  }
  if (!stale_) return std::nullopt;
  return sample(now);
}

VehicleStateSample VehicleStateTracker::sample(Nanos now) const {
  VehicleStateSample s = state_;
  s.valid = speed_arrival_.has_value() && !stale_;
  s.age = now - speed_arrival_.value_or(started_);
  return s;
}

TrackerHealth VehicleStateTracker::assess(Nanos now) {
  const std::uint64_t dropped = counters_.dropped() - dropped_at_last_assess_;
  dropped_at_last_assess_ = counters_.dropped();
  if (stale_) {
    return {TrackerHealth::Level::kError,
            speed_arrival_ ? "no valid " + speed_.name + " frame for " + format_seconds(now - *speed_arrival_) +
                                 " (stale timeout " + format_seconds(options_.stale_timeout) + ")"
                           : "no valid " + speed_.name + " frame since start (" + format_seconds(now - started_) +
                                 ")"};
  }
  std::string warnings;
  const auto check = [&](const Tracked& t, const std::optional<Nanos>& arrival) {
    if (now - arrival.value_or(started_) > options_.stale_timeout) {
      warnings += (warnings.empty() ? "" : "; ") + t.name + " stale";
    }
  };
  check(pedal_, pedal_arrival_);
  check(torque_, torque_arrival_);
  if (dropped > 0) {
    warnings += (warnings.empty() ? "" : "; ") + std::to_string(dropped) + " frame(s) dropped (checksum " +
                std::to_string(counters_.checksum_errors) + ", counter " + std::to_string(counters_.counter_errors) +
                ", length " + std::to_string(counters_.length_errors) + ", implausible speed " +
                std::to_string(counters_.implausible_speeds) + " in total)";
  }
  if (!warnings.empty()) return {TrackerHealth::Level::kWarn, warnings};
  if (!speed_arrival_) return {TrackerHealth::Level::kOk, "waiting for the first " + speed_.name + " frame"};
  return {TrackerHealth::Level::kOk, "receiving"};
}

}  // namespace ddc::vehicle_can_adapter
