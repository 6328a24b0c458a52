#pragma once
/// @file
/// The COMS ECU's side of the bus: one CAN cycle of the plant's readings → the frames of
/// config/coms.dbc, with rolling counters and checksums as the checks file says (the same
/// DbcCodec and checks vehicle_can_adapter decodes with). No DDS, no I/O.

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/can/can_frame.hpp"
#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"
#include "ddc/can/dbc_codec.hpp"

namespace ddc::plant_sim {

/// A signal setting that cannot work with the database (names the setting and the value).
class FrameBuilderConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Which DBC signal carries which reading. The first four are required; an empty name for the
/// others means "the database has no such signal". Defaults: config/coms.dbc, and the same
/// names and scale as vehicle_can_adapter's parameters.
struct ComsSignalNames {
  std::string speed = "WHEEL_SPEED";                          ///< km/h
  std::string accel_pedal = "ACCEL_PEDAL_POSITION";           ///< in its DBC unit, see accel_pedal_scale
  double accel_pedal_scale = 0.01;                            ///< DBC unit → 0..1 (0.01 for %)
  std::string motor_torque = "MOTOR_TORQUE";                  ///< Nm
  std::string speed_status = "WHEEL_SPEED_STATUS";            ///< 0 VALID, 1 BELOW_MIN_SPEED
  std::string accel_pedal_idle = "ACCEL_PEDAL_IDLE";          ///< 1 while the APS reads 0
  std::string motor_torque_demand = "MOTOR_TORQUE_DEMAND";    ///< Nm, the accelerator map's demand
};

/// What the ECU knows in one CAN cycle (Sensors of the plant, plus the map's torque demand).
struct ComsReading {
  double speed_kmh = 0;         ///< reported wheel speed (0 below the minimum detectable speed)
  double accel_pedal = 0;       ///< APS 0..1
  double motor_torque_nm = 0;
  double torque_demand_nm = 0;
};

/// WHEEL_SPEED_STATUS values (VAL_ 416 in config/coms.dbc).
inline constexpr double kSpeedStatusValid = 0;
inline constexpr double kSpeedStatusBelowMinSpeed = 1;

class ComsFrameBuilder {
 public:
  /// Locates every signal, checks that each message it sends gets a value for every signal it
  /// has (a reading, or the counter/checksum of @p checks), and builds the codec.
  /// @throws FrameBuilderConfigError naming the signal setting (e.g. "speed_signal = 'X': no
  ///         message in coms.dbc carries it"), can::CheckConfigError for checks that do not fit.
  ComsFrameBuilder(can::DbcDatabase database, std::vector<can::CheckConfig> checks, ComsSignalNames names);

  /// The frames of one CAN cycle, stamped @p stamp: the pedal and torque messages first, the
  /// speed message last (a receiver that publishes per speed frame then has the cycle's
  /// pedal and torque). Values outside a signal's DBC range are clamped to it; each call
  /// advances every message's rolling counter by one. The frames are valid until the next call.
  const std::vector<can::CanFrame>& build(const ComsReading& reading, std::chrono::nanoseconds stamp);

  /// Restarts the rolling counters at 0.
  void reset();

  /// Names of the messages sent per cycle, in send order.
  std::vector<std::string> message_names() const;
  const ComsSignalNames& names() const { return names_; }

 private:
  enum class Source : std::uint8_t { kSpeed, kSpeedStatus, kPedal, kPedalIdle, kTorque, kTorqueDemand };
  struct Field {
    const can::Signal* signal = nullptr;  // points into codec_.database()
    Source source = Source::kSpeed;
  };
  struct Outgoing {
    std::string message;
    std::vector<Field> fields;
    std::vector<can::SignalInput> inputs;  // parallel to fields, reused every cycle
  };
  double value_of(Source source, const ComsReading& reading) const;

  ComsSignalNames names_;
  can::DbcCodec codec_;
  std::vector<Outgoing> outgoing_;
  std::vector<can::CanFrame> frames_;
};

}  // namespace ddc::plant_sim
