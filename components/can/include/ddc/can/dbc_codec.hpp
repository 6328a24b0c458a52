#pragma once
/// @file dbc_codec.hpp
/// @brief Frames ↔ physical signal values, by a DbcDatabase, with counter/checksum checks.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/can/can_frame.hpp"
#include "ddc/can/checks.hpp"
#include "ddc/can/dbc.hpp"

namespace ddc::can {

/// Encode error (unknown message or signal, value out of range, missing value ...).
class CodecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- raw bit access (pure functions; `data` must cover the signal — the parser checks
// that every signal fits its message, the codec that the frame has the message's length) ----

/// The signal's raw bits, right-aligned, not sign-extended.
std::uint64_t get_raw_value(std::span<const std::uint8_t> data, const Signal& signal);
/// Writes the low `signal.length` bits of `raw` into the signal's bit positions.
void set_raw_value(std::span<std::uint8_t> data, const Signal& signal, std::uint64_t raw);
/// Two's complement value of the low `bits` bits of `raw`.
std::int64_t sign_extend(std::uint64_t raw, int bits);
/// Physical value of a raw bit pattern (sign, IEEE float, factor and offset applied).
double raw_to_physical(const Signal& signal, std::uint64_t raw);
/// Raw bit pattern for a physical value: round((phys − offset) / factor). Throws CodecError
/// naming the signal if the value is not finite, outside [min, max] (when a range is given)
/// or does not fit in the signal's bits.
std::uint64_t physical_to_raw(const Signal& signal, double physical);

/// Outcome of decoding one frame. Statuses past kLengthMismatch still carry decoded values.
enum class DecodeStatus {
  kOk,
  kUnknownMessage,    ///< no message with this id (and id kind) in the database
  kNotDataFrame,      ///< RTR or error frame: nothing to decode
  kLengthMismatch,    ///< payload length differs from the message's; no values decoded
  kChecksumMismatch,  ///< values decoded but untrustworthy; counter state left unchanged
  kCounterRepeated,   ///< rolling counter equal to the previous frame's (stale transmitter)
  kCounterJump,       ///< rolling counter skipped values (frames lost); see counter_gap
};
std::string_view to_string(DecodeStatus status);

struct SignalValue {
  const Signal* signal = nullptr;  ///< points into the codec's database
  double value = 0;                ///< physical value (unit: signal->unit)
  std::uint64_t raw = 0;           ///< raw bits, right-aligned
};

struct DecodedFrame {
  DecodeStatus status = DecodeStatus::kUnknownMessage;
  const Message* message = nullptr;  ///< the frame's message; nullptr if unknown or an error frame
  std::vector<SignalValue> values;   ///< signals present in this frame (multiplexing applied)
  int counter_gap = 0;               ///< kCounterJump: frames missing between the two counters
  std::uint8_t received_checksum = 0;
  std::uint8_t expected_checksum = 0;

  /// The value of a decoded signal, or nullopt if it is not in this frame.
  std::optional<double> get(std::string_view signal_name) const;
};

/// One signal value to encode.
struct SignalInput {
  std::string_view name;
  double value = 0;  ///< physical value
};

/// Decodes and encodes frames by a database, checking counters and checksums where a
/// CheckConfig names them. Holds per-message counter state, so one codec serves one stream.
class DbcCodec {
 public:
  /// Validates `checks` against the database: message and signals exist, the counter has
  /// ≤ 8 bits, the checksum signal is 8 bits on a byte boundary. Throws CheckConfigError
  /// naming the check's origin otherwise.
  explicit DbcCodec(DbcDatabase database, std::vector<CheckConfig> checks = {});
  DbcCodec(const DbcCodec&) = delete;
  DbcCodec& operator=(const DbcCodec&) = delete;
  DbcCodec(DbcCodec&&) = default;
  DbcCodec& operator=(DbcCodec&&) = default;
  ~DbcCodec() = default;

  const DbcDatabase& database() const { return database_; }

  /// Decodes into `out`, reusing its storage (no allocation once `out.values` has grown).
  DecodeStatus decode(const CanFrame& frame, DecodedFrame& out);
  DecodedFrame decode(const CanFrame& frame);

  /// Encodes a frame of `message_name`. Every signal present for the given multiplexor value
  /// needs a value, except a configured counter (filled from the codec's transmit counter
  /// unless given) and checksum (always computed). Throws CodecError naming the message and
  /// signal for unknown or missing signals and out-of-range values.
  CanFrame encode(std::string_view message_name, std::span<const SignalInput> values);
  CanFrame encode(std::string_view message_name, std::initializer_list<SignalInput> values) {
    return encode(message_name, std::span<const SignalInput>(values.begin(), values.size()));
  }

  /// Forgets the last received counters and restarts transmit counters at 0.
  void reset_sequence();

 private:
  struct MessageState {
    const Signal* multiplexor = nullptr;
    const Signal* counter = nullptr;
    const Signal* checksum = nullptr;
    ChecksumAlgorithm algorithm = ChecksumAlgorithm::kNone;
    std::optional<std::uint64_t> last_counter;  // last received
    std::uint64_t next_tx_counter = 0;
  };

  MessageState& state_of(const Message& message);
  void check_sequence(const Message& message, DecodedFrame& out);

  DbcDatabase database_;
  std::vector<MessageState> states_;  // parallel to database_.messages
};

}  // namespace ddc::can
