#include "ddc/can/dbc_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <sstream>

namespace ddc::can {
namespace {

constexpr std::uint64_t low_mask(int bits) {
  return bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
}

// Index one past the last payload byte the signal touches.
std::size_t end_byte(const Signal& s) {
  if (s.byte_order == ByteOrder::kLittleEndian) {
    return static_cast<std::size_t>(s.start_bit + s.length - 1) / 8 + 1;
  }
  // Motorola: position of the LSB counted MSB-first (byte 0 bit 7 = 0, byte 0 bit 0 = 7, ...).
  const int msb_linear = (s.start_bit / 8) * 8 + (7 - s.start_bit % 8);
  return static_cast<std::size_t>(msb_linear + s.length - 1) / 8 + 1;
}

void require_fits(std::size_t size, const Signal& s) {
  if (s.length < 1 || s.length > 64 || s.start_bit < 0 || end_byte(s) > size) {
    throw CodecError("signal " + s.name + " (start bit " + std::to_string(s.start_bit) + ", " +
                     std::to_string(s.length) + " bits) does not fit in " + std::to_string(size) +
                     " payload bytes");
  }
}

std::string format_value(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

std::uint64_t get_raw_value(std::span<const std::uint8_t> data, const Signal& signal) {
  require_fits(data.size(), signal);
  std::uint64_t raw = 0;
  if (signal.byte_order == ByteOrder::kLittleEndian) {
    // LSB first: the first chunk is the high part of the start byte.
    int bit = signal.start_bit;
    int got = 0;
    while (got < signal.length) {
      const int offset = bit % 8;
      const int take = std::min(8 - offset, signal.length - got);
      const std::uint64_t chunk = (data[static_cast<std::size_t>(bit / 8)] >> offset) & low_mask(take);
      raw |= chunk << got;
      got += take;
      bit += take;
    }
  } else {
    // MSB first: from the start bit down to bit 0 of its byte, then whole following bytes.
    std::size_t byte = static_cast<std::size_t>(signal.start_bit / 8);
    int msb = signal.start_bit % 8;
    int remaining = signal.length;
    while (remaining > 0) {
      const int take = std::min(msb + 1, remaining);
      const int shift = msb + 1 - take;
      const std::uint64_t chunk = (data[byte] >> shift) & low_mask(take);
      raw = (take == 64 ? 0 : raw << take) | chunk;
      remaining -= take;
      ++byte;
      msb = 7;
    }
  }
  return raw;
}

void set_raw_value(std::span<std::uint8_t> data, const Signal& signal, std::uint64_t raw) {
  require_fits(data.size(), signal);
  raw &= low_mask(signal.length);
  if (signal.byte_order == ByteOrder::kLittleEndian) {
    int bit = signal.start_bit;
    int done = 0;
    while (done < signal.length) {
      const int offset = bit % 8;
      const int take = std::min(8 - offset, signal.length - done);
      const auto mask = static_cast<std::uint8_t>(low_mask(take) << offset);
      const auto bits = static_cast<std::uint8_t>(((raw >> done) & low_mask(take)) << offset);
      auto& byte = data[static_cast<std::size_t>(bit / 8)];
      byte = static_cast<std::uint8_t>((byte & ~mask) | bits);
      done += take;
      bit += take;
    }
  } else {
    std::size_t index = static_cast<std::size_t>(signal.start_bit / 8);
    int msb = signal.start_bit % 8;
    int remaining = signal.length;
    while (remaining > 0) {
      const int take = std::min(msb + 1, remaining);
      const int shift = msb + 1 - take;
      const auto mask = static_cast<std::uint8_t>(low_mask(take) << shift);
      const auto bits = static_cast<std::uint8_t>(((raw >> (remaining - take)) & low_mask(take)) << shift);
      auto& byte = data[index];
      byte = static_cast<std::uint8_t>((byte & ~mask) | bits);
      remaining -= take;
      ++index;
      msb = 7;
    }
  }
}

std::int64_t sign_extend(std::uint64_t raw, int bits) {
  if (bits >= 64) return static_cast<std::int64_t>(raw);
  raw &= low_mask(bits);
  if ((raw >> (bits - 1)) & 1U) raw |= ~low_mask(bits);
  return static_cast<std::int64_t>(raw);
}

double raw_to_physical(const Signal& signal, std::uint64_t raw) {
  double scaled = 0;
  switch (signal.value_type) {
    case ValueType::kFloat32:
      scaled = static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw)));
      break;
    case ValueType::kFloat64:
      scaled = std::bit_cast<double>(raw);
      break;
    case ValueType::kInteger:
      scaled = signal.is_signed ? static_cast<double>(sign_extend(raw, signal.length))
                                : static_cast<double>(raw);
      break;
  }
  return scaled * signal.factor + signal.offset;
}

std::uint64_t physical_to_raw(const Signal& signal, double physical) {
  // Built only on error: formatting is far slower than the conversion itself.
  const auto what = [&] { return signal.name + " = " + format_value(physical); };
  if (!std::isfinite(physical)) throw CodecError(what() + ": not a finite number");
  if (signal.has_range()) {
    // Ranges in DBC files are written rounded; allow a millionth of a step beyond them.
    const double tolerance = std::abs(signal.factor) * 1e-6;
    if (physical < signal.min - tolerance || physical > signal.max + tolerance) {
      throw CodecError(what() + ": outside [" + format_value(signal.min) + ", " +
                       format_value(signal.max) + "]" + (signal.unit.empty() ? "" : " " + signal.unit));
    }
  }
  const double scaled = (physical - signal.offset) / signal.factor;
  switch (signal.value_type) {
    case ValueType::kFloat32:
      // Converting a double beyond float's range is undefined behaviour: check first.
      if (!std::isfinite(scaled) || std::abs(scaled) > static_cast<double>(std::numeric_limits<float>::max())) {
        throw CodecError(what() + ": does not fit in a 32-bit float");
      }
      return std::bit_cast<std::uint32_t>(static_cast<float>(scaled));
    case ValueType::kFloat64:
      return std::bit_cast<std::uint64_t>(scaled);
    case ValueType::kInteger:
      break;
  }
  const double raw = std::round(scaled);
  const int n = signal.length;
  if (signal.is_signed) {
    // [-2^(n-1), 2^(n-1)): the upper bound is exclusive because 2^63 - 1 is not a double.
    const double limit = std::ldexp(1.0, n - 1);
    if (raw < -limit || raw >= limit) {
      throw CodecError(what() + ": raw " + format_value(raw) + " does not fit in " + std::to_string(n) +
                       " signed bits");
    }
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(raw)) & low_mask(n);
  }
  if (raw < 0 || raw >= std::ldexp(1.0, n)) {
    throw CodecError(what() + ": raw " + format_value(raw) + " does not fit in " + std::to_string(n) +
                     " unsigned bits");
  }
  return static_cast<std::uint64_t>(raw);
}

std::string_view to_string(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kUnknownMessage: return "unknown_message";
    case DecodeStatus::kNotDataFrame: return "not_data_frame";
    case DecodeStatus::kLengthMismatch: return "length_mismatch";
    case DecodeStatus::kChecksumMismatch: return "checksum_mismatch";
    case DecodeStatus::kCounterRepeated: return "counter_repeated";
    case DecodeStatus::kCounterJump: return "counter_jump";
  }
  return "?";
}

std::optional<double> DecodedFrame::get(std::string_view signal_name) const {
  for (const SignalValue& v : values) {
    if (v.signal->name == signal_name) return v.value;
  }
  return std::nullopt;
}

DbcCodec::DbcCodec(DbcDatabase database, std::vector<CheckConfig> checks)
    : database_(std::move(database)), states_(database_.messages.size()) {
  database_.build_index();
  for (std::size_t i = 0; i < states_.size(); ++i) states_[i].multiplexor = database_.messages[i].multiplexor();
  for (const CheckConfig& check : checks) {
    const std::string at = (check.origin.empty() ? std::string("checks") : check.origin) + ": ";
    const Message* m = database_.find_message(check.message);
    if (m == nullptr) throw CheckConfigError(at + "no message '" + check.message + "' in " + database_.source);
    MessageState& st = state_of(*m);
    if (!check.counter_signal.empty()) {
      st.counter = m->find_signal(check.counter_signal);
      if (st.counter == nullptr) {
        throw CheckConfigError(at + "message " + m->name + " has no counter signal '" + check.counter_signal + "'");
      }
      if (st.counter->length > 8 || st.counter->value_type != ValueType::kInteger || st.counter->multiplexer_value) {
        throw CheckConfigError(at + "counter " + m->name + "." + st.counter->name +
                               " must be a plain integer of at most 8 bits");
      }
    }
    if (!check.checksum_signal.empty()) {
      st.checksum = m->find_signal(check.checksum_signal);
      if (st.checksum == nullptr) {
        throw CheckConfigError(at + "message " + m->name + " has no checksum signal '" + check.checksum_signal + "'");
      }
      const int aligned_start = st.checksum->byte_order == ByteOrder::kLittleEndian ? 0 : 7;
      if (st.checksum->length != 8 || st.checksum->start_bit % 8 != aligned_start ||
          st.checksum->multiplexer_value) {
        throw CheckConfigError(at + "checksum " + m->name + "." + st.checksum->name +
                               " must be 8 bits on a byte boundary");
      }
      st.algorithm = check.checksum;
      if (st.algorithm == ChecksumAlgorithm::kNone) {
        throw CheckConfigError(at + "checksum signal " + st.checksum->name + " needs an algorithm");
      }
    }
  }
}

DbcCodec::MessageState& DbcCodec::state_of(const Message& message) {
  return states_[static_cast<std::size_t>(&message - database_.messages.data())];
}

void DbcCodec::reset_sequence() {
  for (MessageState& st : states_) {
    st.last_counter.reset();
    st.next_tx_counter = 0;
  }
}

DecodedFrame DbcCodec::decode(const CanFrame& frame) {
  DecodedFrame out;
  decode(frame, out);
  return out;
}

DecodeStatus DbcCodec::decode(const CanFrame& frame, DecodedFrame& out) {
  out.values.clear();
  out.counter_gap = 0;
  out.received_checksum = 0;
  out.expected_checksum = 0;
  out.message = nullptr;
  if (frame.error) return out.status = DecodeStatus::kNotDataFrame;
  const Message* m = database_.find_message(frame.id, frame.extended);
  out.message = m;
  if (m == nullptr) return out.status = DecodeStatus::kUnknownMessage;
  if (frame.rtr) return out.status = DecodeStatus::kNotDataFrame;
  if (frame.length != m->length) return out.status = DecodeStatus::kLengthMismatch;

  const std::span<const std::uint8_t> payload = frame.payload();
  MessageState& st = state_of(*m);
  const Signal* mux = st.multiplexor;
  const std::uint64_t mux_raw = mux != nullptr ? get_raw_value(payload, *mux) : 0;
  for (const Signal& s : m->signals) {
    if (s.multiplexer_value && (mux == nullptr || *s.multiplexer_value != mux_raw)) continue;
    const std::uint64_t raw = get_raw_value(payload, s);
    out.values.push_back(SignalValue{&s, raw_to_physical(s, raw), raw});
  }

  out.status = DecodeStatus::kOk;
  if (st.checksum != nullptr) {
    const auto byte = static_cast<std::size_t>(st.checksum->start_bit / 8);
    out.received_checksum = payload[byte];
    out.expected_checksum = compute_checksum(st.algorithm, frame.id, payload, byte);
    if (out.received_checksum != out.expected_checksum) return out.status = DecodeStatus::kChecksumMismatch;
  }
  if (st.counter != nullptr) {
    const std::uint64_t counter = get_raw_value(payload, *st.counter);
    const std::uint64_t modulus = std::uint64_t{1} << st.counter->length;
    if (st.last_counter) {
      if (counter == *st.last_counter) {
        out.status = DecodeStatus::kCounterRepeated;
      } else if (counter != (*st.last_counter + 1) % modulus) {
        out.status = DecodeStatus::kCounterJump;
        out.counter_gap = static_cast<int>((counter + modulus - *st.last_counter - 1) % modulus);
      }
    }
    st.last_counter = counter;
  }
  return out.status;
}

CanFrame DbcCodec::encode(std::string_view message_name, std::span<const SignalInput> values) {
  const Message* m = database_.find_message(message_name);
  if (m == nullptr) {
    throw CodecError("encode: no message '" + std::string(message_name) + "' in " + database_.source);
  }
  const auto context = [m] { return "encode " + m->name + ": "; };  // only on error
  MessageState& st = state_of(*m);

  // Which input belongs to which signal (by index into m->signals).
  std::vector<const SignalInput*> given(m->signals.size(), nullptr);
  for (const SignalInput& in : values) {
    const Signal* s = m->find_signal(in.name);
    if (s == nullptr) throw CodecError(context() + "no signal '" + std::string(in.name) + "'");
    if (s == st.checksum) throw CodecError(context() + s->name + " is a checksum; the codec computes it");
    auto& slot = given[static_cast<std::size_t>(s - m->signals.data())];
    if (slot != nullptr) throw CodecError(context() + "signal " + s->name + " given twice");
    slot = &in;
  }

  CanFrame frame;
  frame.id = m->id;
  frame.extended = m->extended;
  frame.fd = m->length > kClassicMaxLength;
  frame.length = static_cast<std::uint8_t>(m->length);
  const std::span<std::uint8_t> payload(frame.data.data(), m->length);

  const Signal* mux = m->multiplexor();
  std::uint64_t mux_raw = 0;
  if (mux != nullptr) {
    const SignalInput* in = given[static_cast<std::size_t>(mux - m->signals.data())];
    if (in == nullptr) throw CodecError(context() + "missing value for multiplexor " + mux->name);
    try {
      mux_raw = physical_to_raw(*mux, in->value);
    } catch (const CodecError& e) {
      throw CodecError(context() + e.what());
    }
  }

  for (std::size_t i = 0; i < m->signals.size(); ++i) {
    const Signal& s = m->signals[i];
    const SignalInput* in = given[i];
    if (s.multiplexer_value && *s.multiplexer_value != mux_raw) {
      if (in != nullptr) {
        throw CodecError(context() + s.name + " is present only when " + mux->name + " = " +
                         std::to_string(*s.multiplexer_value) + ", not " + std::to_string(mux_raw));
      }
      continue;
    }
    if (&s == st.checksum) continue;
    std::uint64_t raw = 0;
    if (in != nullptr) {
      try {
        raw = physical_to_raw(s, in->value);
      } catch (const CodecError& e) {
        throw CodecError(context() + e.what());
      }
    } else if (&s == st.counter) {
      raw = st.next_tx_counter;
    } else {
      throw CodecError(context() + "missing value for signal " + s.name);
    }
    if (&s == st.counter) st.next_tx_counter = (raw + 1) % (std::uint64_t{1} << s.length);
    set_raw_value(payload, s, raw);
  }
  if (st.checksum != nullptr) {
    const auto byte = static_cast<std::size_t>(st.checksum->start_bit / 8);
    payload[byte] = compute_checksum(st.algorithm, frame.id, payload, byte);
  }
  return frame;
}

}  // namespace ddc::can
