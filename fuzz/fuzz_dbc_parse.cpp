// Bytes → DBC parser. Properties: parsing never crashes; non-strict parsing never even throws
// (every quirk becomes a warning); a text strict parsing accepts reads the same without quirk
// warnings in non-strict mode; and any database the parser returns can be used by the codec on
// any frame without reading out of bounds.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "ddc/can/dbc_codec.hpp"

namespace {

std::size_t signal_count(const ddc::can::DbcDatabase& db) {
  std::size_t n = 0;
  for (const ddc::can::Message& m : db.messages) n += m.signals.size();
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ddc::can::DbcDatabase db;
  try {
    db = ddc::can::parse_dbc_string(text, "fuzz.dbc");
  } catch (const ddc::can::DbcError&) {
    __builtin_trap();  // non-strict parsing reports quirks as warnings, never as an error
  }
  ddc::can::DbcParseOptions strict_options;
  strict_options.strict = true;
  std::optional<ddc::can::DbcDatabase> strict;
  try {
    strict = ddc::can::parse_dbc_string(text, "fuzz.dbc", strict_options);
  } catch (const ddc::can::DbcError&) {
  }
  if (strict) {
    const bool quirks = std::any_of(db.warnings.begin(), db.warnings.end(), [](const ddc::can::DbcWarning& w) {
      return w.kind != ddc::can::DbcWarningKind::kUnresolvedReference;
    });
    if (quirks || strict->messages.size() != db.messages.size() || signal_count(*strict) != signal_count(db)) {
      __builtin_trap();
    }
  }
  ddc::can::DbcCodec codec(std::move(db));
  ddc::can::DecodedFrame out;
  for (const ddc::can::Message& m : codec.database().messages) {
    // A frame of the message's own length, filled from the input, and one of the wrong length.
    std::vector<std::uint8_t> payload(m.length);
    for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = size > 0 ? data[i % size] : 0;
    ddc::can::CanFrame frame;
    frame.id = m.id;
    frame.extended = m.extended;
    frame.fd = m.length > 8;
    frame.length = static_cast<std::uint8_t>(m.length);
    std::copy(payload.begin(), payload.end(), frame.data.begin());
    codec.decode(frame, out);
    std::vector<ddc::can::SignalInput> inputs;
    for (const ddc::can::SignalValue& v : out.values) inputs.push_back({v.signal->name, v.value});
    try {
      codec.encode(m.name, inputs);
    } catch (const ddc::can::CodecError&) {
      // decoded values outside the DBC's [min|max] range are legitimately rejected
    }
    frame.length = static_cast<std::uint8_t>(m.length == 0 ? 1 : m.length - 1);
    codec.decode(frame, out);
  }
  return 0;
}
