#pragma once
/// @file
/// Builds the trainer's stream CSV rows (ddcnet/stream.hpp) from the recorded topics: one row
/// per `musashi/joint_command`, i.e. at the control rate, with the state latest received
/// before it. No DDS.

#include <cstdint>
#include <optional>

#include "ddc/control/state_estimator.hpp"
#include "ddc/dataset_recorder/samples.hpp"
#include "ddc/ddcnet/stream.hpp"

namespace ddc::dataset_recorder {

struct StreamBuilderOptions {
  /// The control period [s]: the dt of the acceleration and ankle-velocity differences, as
  /// ddc_experiment uses it (the nominal period, not the stamp difference). > 0.
  double control_period_s = 0.2;
  /// A vehicle/state older than this at the command's stamp is missing [s]. > 0.
  double max_state_age_s = 0.5;
  /// Two commands further apart than this many periods: the differences restart at 0
  /// (they would span a gap, not one tick). >= 1.
  double gap_periods = 2.0;
};

/// Why commands gave no row (counted while a session records).
struct StreamSkips {
  std::uint64_t no_vehicle_state = 0;       ///< none received yet
  std::uint64_t invalid_vehicle_state = 0;  ///< the latest has valid = false
  std::uint64_t stale_vehicle_state = 0;    ///< the latest is older than max_state_age_s
  std::uint64_t no_joint_state = 0;         ///< none yet, or without a position
  std::uint64_t empty_command = 0;          ///< a command without a position
  std::uint64_t time_not_increasing = 0;    ///< stamp not after the previous row's
  std::uint64_t total() const {
    return no_vehicle_state + invalid_vehicle_state + stale_vehicle_state + no_joint_state + empty_command +
           time_not_increasing;
  }
  bool operator==(const StreamSkips&) const = default;
};

/// The row of a command, from the latest samples:
/// - time_s = (command stamp − origin) / 1e9, origin = the session's start (node time) [s];
///   rows whose time does not increase are skipped;
/// - velocity_kmh = latest vehicle/state speed; joint_angle_deg = latest joint_state
///   position_deg[0]; acceleration_mps2 and joint_velocity_dps from control::StateEstimator
///   with dt = control_period_s, exactly as ddc_experiment (0 on the first row, and on the
///   first row after a skipped command or a gap of more than gap_periods);
/// - command_deg = the command's position_deg[0];
/// - target_kmh = latest controller/status target_kmh; before any status, a constant
///   controller/target's speed; before either, 0 (counted in rows_without_target()).
class StreamRowBuilder {
 public:
  /// @throws RecorderError for an option out of range (named).
  explicit StreamRowBuilder(StreamBuilderOptions options);

  void on_vehicle_state(const VehicleStateSample& s) { vehicle_ = s; }
  void on_joint_state(const JointStateSample& s);
  void on_target(const ControllerTargetSample& s);
  void on_status(const ControllerStatusSample& s) { status_target_kmh_ = s.target_kmh; }

  /// The row for @p command, or nothing (and a skip is counted).
  std::optional<ddcnet::StreamRow> on_command(const JointCommandSample& command, std::int64_t origin_ns);

  /// A new session: differences restart, time restarts, counters are zeroed. The latest
  /// samples are kept (they are still the latest).
  void restart();

  const StreamSkips& skips() const { return skips_; }
  std::uint64_t rows() const { return rows_; }
  std::uint64_t rows_without_target() const { return rows_without_target_; }
  std::uint64_t estimator_restarts() const { return estimator_restarts_; }

 private:
  std::optional<ddcnet::StreamRow> skip(std::uint64_t& counter);

  StreamBuilderOptions options_;
  control::StateEstimator estimator_;
  std::optional<VehicleStateSample> vehicle_;
  std::optional<double> joint_angle_deg_;
  std::optional<double> status_target_kmh_;
  std::optional<double> constant_target_kmh_;
  std::optional<double> last_time_s_;  ///< of the last row
  bool restart_differences_ = true;
  StreamSkips skips_;
  std::uint64_t rows_ = 0;
  std::uint64_t rows_without_target_ = 0;
  std::uint64_t estimator_restarts_ = 0;
};

}  // namespace ddc::dataset_recorder
