// Bytes → the three ways a frame reaches us. The first input byte picks the target:
//   0: a raw frame (id, flags, length, data) decoded against coms.dbc (with its checks) and the
//      real databases of DDC_SHARED_DATA_DIR/dbc, if present;
//   1: a cannelloni datagram (must round-trip through encode when it parses);
//   2: a candump -L line (must round-trip through format when it parses).
// Properties: no crash, no sanitizer report, only the documented exceptions.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/can/candump.hpp"
#include "ddc/can/cannelloni.hpp"
#include "ddc/can/dbc_codec.hpp"

namespace {

std::vector<std::unique_ptr<ddc::can::DbcCodec>>& codecs() {
  static std::vector<std::unique_ptr<ddc::can::DbcCodec>> all = [] {
    std::vector<std::unique_ptr<ddc::can::DbcCodec>> c;
    const std::string config = DDC_CONFIG_DIR;
    c.push_back(std::make_unique<ddc::can::DbcCodec>(ddc::can::load_dbc(config + "/coms.dbc"),
                                                     ddc::can::load_check_config(config + "/coms_checks.yaml")));
    for (const char* name : {"toyota_prius_2010_pt.dbc", "vw_mqb.dbc", "tesla_can.dbc"}) {
      const std::string path = std::string(DDC_SHARED_DATA_DIR) + "/dbc/" + name;
      if (std::filesystem::exists(path)) c.push_back(std::make_unique<ddc::can::DbcCodec>(ddc::can::load_dbc(path)));
    }
    return c;
  }();
  return all;
}

void fuzz_frame(const std::uint8_t* d, std::size_t n) {
  if (n < 6) return;
  ddc::can::CanFrame f;
  const std::uint32_t id = (std::uint32_t{d[0]} << 24) | (std::uint32_t{d[1]} << 16) | (std::uint32_t{d[2]} << 8) | d[3];
  f.extended = (d[4] & 1) != 0;
  f.rtr = (d[4] & 2) != 0;
  f.error = (d[4] & 4) != 0;
  f.fd = (d[4] & 8) != 0;
  // Ids of the databases are small: fold most inputs onto them so decoding is exercised.
  f.id = (d[4] & 16) != 0 ? id & ddc::can::kExtendedIdMax : id % 0x800;
  f.length = static_cast<std::uint8_t>(d[5] % 65);  // any length, even ones no bus carries
  const std::size_t copy = std::min<std::size_t>(n - 6, f.data.size());
  std::copy_n(d + 6, copy, f.data.begin());
  ddc::can::DecodedFrame out;
  for (auto& codec : codecs()) {
    codec->decode(f, out);
    for (const ddc::can::SignalValue& v : out.values) {
      if (v.signal == nullptr) std::abort();
    }
  }
}

void fuzz_cannelloni(const std::uint8_t* d, std::size_t n) {
  ddc::can::CannelloniPacket packet;
  try {
    packet = ddc::can::decode_cannelloni(std::span<const std::uint8_t>(d, n));
  } catch (const ddc::can::CannelloniError&) {
    return;
  }
  const std::vector<std::uint8_t> again = ddc::can::encode_cannelloni(packet.frames, packet.sequence);
  const ddc::can::CannelloniPacket reparsed = ddc::can::decode_cannelloni(again);
  if (reparsed.frames.size() != packet.frames.size()) std::abort();
  for (std::size_t i = 0; i < packet.frames.size(); ++i) {
    if (!(reparsed.frames[i] == packet.frames[i])) std::abort();
  }
}

void fuzz_candump(const std::uint8_t* d, std::size_t n) {
  const std::string_view line(reinterpret_cast<const char*>(d), n);
  ddc::can::LogRecord record;
  try {
    record = ddc::can::parse_candump_line(line, "fuzz.log", 1);
  } catch (const ddc::can::CandumpError&) {
    return;
  }
  if (record.interface.find_first_of(" \t\r\n") != std::string::npos) return;  // cannot be written back
  const std::string formatted = ddc::can::format_candump_line(record.frame, record.interface);
  const ddc::can::LogRecord reparsed = ddc::can::parse_candump_line(formatted, "formatted", 1);
  if (!(reparsed.frame == record.frame) || reparsed.interface != record.interface) std::abort();
  const auto us = [](std::chrono::nanoseconds t) { return t.count() / 1000; };  // written with µs resolution
  if (us(reparsed.frame.timestamp) != us(record.frame.timestamp)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  switch (data[0] % 3) {
    case 0: fuzz_frame(data + 1, size - 1); break;
    case 1: fuzz_cannelloni(data + 1, size - 1); break;
    default: fuzz_candump(data + 1, size - 1); break;
  }
  return 0;
}
