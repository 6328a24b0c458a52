#pragma once
/// @file
/// COMS CAN frames → vehicle state samples: decoding with counter/checksum/length checks,
/// the filtered acceleration, and speed-frame staleness. No DDS, no wall clock: every time is
/// passed in (node clock, ns), so tests run in simulated time.

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "ddc/can/can_frame.hpp"
#include "ddc/can/dbc_codec.hpp"

namespace ddc::vehicle_can_adapter {

using Nanos = std::chrono::nanoseconds;

/// A tracker option that cannot work with the database (unknown signal, bad number).
class TrackerConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TrackerOptions {
  std::string speed_signal = "WHEEL_SPEED";                 ///< km/h
  std::string accel_pedal_signal = "ACCEL_PEDAL_POSITION";  ///< in its DBC unit, see accel_pedal_scale
  std::string motor_torque_signal = "MOTOR_TORQUE";         ///< Nm
  double accel_pedal_scale = 0.01;  ///< DBC unit → 0..1 (0.01 for a signal in %)
  /// No accepted speed frame for longer than this → stale (valid = false). Also applies to the
  /// pedal and torque signals, whose staleness is reported but does not invalidate the state.
  Nanos stale_timeout{std::chrono::milliseconds(100)};
  /// Time constant of the first-order low-pass on the speed derivative [s]; 0 = unfiltered.
  double accel_filter_tau_s = 0.1;
  /// Differentiate over the frames' own timestamps (kernel receive time, or the log's time on
  /// replay) when they have one; false = over the arrival times passed in (needed when the node
  /// runs on sim time, which the kernel's clock knows nothing of).
  bool use_frame_timestamps = true;
  /// Plausibility: a speed above this is no reading of this car (the COMS governor is 60 km/h):
  /// the frame is dropped (FrameCounters::implausible_speeds) [km/h]; <= 0 = no check.
  double max_speed_kmh = 70.0;
  /// Plausibility: a speed that differs from the last accepted one by more than
  /// max_accel_mps2 · (time since it) + speed_slack_kmh is a jump no car makes: dropped [m/s²];
  /// <= 0 = no check. Times are arrival times (node clock), so after a gap more change is allowed.
  double max_accel_mps2 = 10.0;
  /// Slack of the jump check for quantization, sensor noise and arrival jitter [km/h].
  double speed_slack_kmh = 1.0;
  /// The sender's period of the speed message. Each speed frame since the last accepted one
  /// (those the rolling counter says were lost included) allows max_accel_mps2 · period of
  /// change, whatever the arrival times say: a backlog drained at once, or a sim clock that
  /// stalls while frames flow, bunches arrival times, and a car's real change across the frames
  /// would look like a jump. The allowance is the larger of the two. < 0 = the DBC's
  /// GenMsgCycleTime of the speed message (0 when it has none); 0 = arrival times only.
  Nanos speed_frame_period{-1};
};

/// What vehicle/state carries (DESIGN §4).
struct VehicleStateSample {
  Nanos stamp{0};              ///< arrival time of the newest speed frame (node clock)
  double speed_kmh = 0;
  double accel_mps2 = 0;       ///< filtered d(speed)/dt; 0 until two speed frames arrived
  double accel_pedal = 0;      ///< 0..1; 0 until a pedal frame arrived
  double motor_torque_nm = 0;  ///< 0 until a torque frame arrived
  bool valid = false;          ///< false while the speed is stale (or never arrived)
  Nanos age{0};                ///< time since the newest speed frame (since start() if none)
};

/// Frame statistics since start(); all monotonic.
struct FrameCounters {
  std::uint64_t received = 0;         ///< every frame passed to on_frame()
  std::uint64_t used = 0;             ///< frames of a tracked message that passed every check
  std::uint64_t speed_frames = 0;     ///< used frames that carried the speed
  std::uint64_t checksum_errors = 0;  ///< dropped: checksum mismatch
  std::uint64_t counter_errors = 0;   ///< dropped: rolling counter repeated (stale transmitter)
  std::uint64_t length_errors = 0;    ///< dropped: payload length differs from the DBC's (DLC)
  std::uint64_t implausible_speeds = 0;  ///< dropped: speed above max_speed_kmh or an impossible jump
  std::uint64_t counter_jumps = 0;    ///< used, but the counter skipped: frames were lost
  std::uint64_t frames_lost = 0;      ///< frames the counter jumps imply were lost
  std::uint64_t ignored = 0;          ///< unknown id, untracked message, RTR or error frame
  std::uint64_t stale_events = 0;     ///< times the speed went stale

  std::uint64_t dropped() const { return checksum_errors + counter_errors + length_errors + implausible_speeds; }
};

/// Health of the input, for the node's diagnostic.
struct TrackerHealth {
  enum class Level : std::uint8_t { kOk, kWarn, kError };
  Level level = Level::kOk;
  std::string message;
};

/// Tracks the vehicle state from a stream of frames. Frames of any message are accepted; the
/// three configured signals are picked from whichever messages carry them.
class VehicleStateTracker {
 public:
  /// @throws TrackerConfigError if a signal is in no message of the database, or an option is
  ///         out of range (negative timeout/tau, non-finite scale).
  VehicleStateTracker(can::DbcCodec codec, TrackerOptions options);

  /// Forgets all state and counters; the stale timeout runs from @p now.
  void start(Nanos now);

  /// Decodes one frame that arrived at @p now. Returns the new state when the frame carried a
  /// valid speed; nullopt for dropped, ignored and pedal/torque-only frames.
  std::optional<VehicleStateSample> on_frame(const can::CanFrame& frame, Nanos now);

  /// Checks staleness at @p now. While the speed is stale, returns a sample with valid = false
  /// (the last known values, age since the newest speed frame) for the node to publish;
  /// nullopt while fresh.
  std::optional<VehicleStateSample> on_tick(Nanos now);

  /// True after on_tick() found the speed stale, until the next speed frame.
  bool stale() const { return stale_; }
  const FrameCounters& counters() const { return counters_; }
  const TrackerOptions& options() const { return options_; }
  /// The period the jump check allows per speed frame (TrackerOptions::speed_frame_period, or the
  /// DBC's GenMsgCycleTime); 0 = none.
  Nanos speed_frame_period() const { return speed_frame_period_; }
  /// The newest state (valid = !stale()), age measured at @p now.
  VehicleStateSample sample(Nanos now) const;

  /// Error while the speed is stale; warning when the pedal or torque is stale or frames were
  /// dropped since the previous call; ok otherwise.
  TrackerHealth assess(Nanos now);

 private:
  struct Tracked {
    std::uint32_t id = 0;
    bool extended = false;
    std::string name;
  };
  static Tracked locate(const can::DbcDatabase& db, const std::string& signal, const char* option);
  static Nanos dbc_cycle_time(const can::DbcDatabase& db, const Tracked& t);
  static bool carries(const Tracked& t, const can::CanFrame& f) { return t.id == f.id && t.extended == f.extended; }
  void update_acceleration(double speed_kmh, Nanos sample_time);
  /// True when @p speed_kmh, arriving at @p now, is a speed this car can have (the options' checks).
  bool plausible(double speed_kmh, Nanos now) const;

  can::DbcCodec codec_;
  TrackerOptions options_;
  Tracked speed_, pedal_, torque_;
  can::DecodedFrame decoded_;  // reused: no allocation per frame once grown

  FrameCounters counters_;
  std::uint64_t dropped_at_last_assess_ = 0;
  Nanos started_{0};
  std::optional<Nanos> speed_arrival_, pedal_arrival_, torque_arrival_;
  Nanos speed_frame_period_{0};
  /// Speed frames sent since the last accepted one, by the rolling counter (this one included).
  std::uint64_t speed_frames_since_accepted_ = 0;
  std::optional<Nanos> previous_speed_time_;  // derivative base: frame or arrival time
  double previous_speed_kmh_ = 0;
  VehicleStateSample state_;
  bool stale_ = false;
};

}  // namespace ddc::vehicle_can_adapter
