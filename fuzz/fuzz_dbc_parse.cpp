// Bytes → DBC parser. Properties: parsing never crashes (only DbcError), and any database the
// parser accepts can be used by the codec on any frame without reading out of bounds.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "ddc/can/dbc_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  ddc::can::DbcDatabase db;
  try {
    db = ddc::can::parse_dbc_string(text, "fuzz.dbc");
  } catch (const ddc::can::DbcError&) {
    return 0;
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
