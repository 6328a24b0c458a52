// Frame decode throughput (frames/s): the COMS wheel-speed frame with its counter and
// checksum checks, a multi-signal frame, and DBC parsing of vw_mqb.dbc and of the largest real
// database.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "ddc/can/cannelloni.hpp"
#include "ddc/can/candump.hpp"
#include "ddc/can/dbc_codec.hpp"

namespace {

using ddc::can::CanFrame;
using ddc::can::DbcCodec;
using ddc::can::DecodedFrame;

const std::string kComsDbc = std::string(DDC_CONFIG_DIR) + "/coms.dbc";
const std::string kComsChecks = std::string(DDC_CONFIG_DIR) + "/coms_checks.yaml";
const std::string kVwDbc = std::string(DDC_SHARED_DATA_DIR) + "/dbc/vw_mqb.dbc";

// 16 consecutive wheel-speed frames, so the counter check sees a clean sequence.
std::vector<CanFrame> speed_frames(DbcCodec& codec) {
  std::vector<CanFrame> frames;
  for (int i = 0; i < 16; ++i) {
    frames.push_back(codec.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 10.0 + i}, {"WHEEL_SPEED_STATUS", 0}}));
  }
  return frames;
}

void BM_DecodeComsWheelSpeed(benchmark::State& state) {
  DbcCodec codec(ddc::can::load_dbc(kComsDbc), ddc::can::load_check_config(kComsChecks));
  const std::vector<CanFrame> frames = speed_frames(codec);
  DecodedFrame out;
  std::size_t i = 0;
  for (auto _ : state) {
    codec.decode(frames[i++ & 15], out);
    benchmark::DoNotOptimize(out.values.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DecodeComsWheelSpeed);

void BM_EncodeComsWheelSpeed(benchmark::State& state) {
  DbcCodec codec(ddc::can::load_dbc(kComsDbc), ddc::can::load_check_config(kComsChecks));
  for (auto _ : state) {
    CanFrame f = codec.encode("COMS_WHEEL_SPEED", {{"WHEEL_SPEED", 12.34}, {"WHEEL_SPEED_STATUS", 0}});
    benchmark::DoNotOptimize(f.data.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodeComsWheelSpeed);

// VW MQB ESP_21: 27 Intel signals in 8 bytes.
void BM_DecodeMultiSignalFrame(benchmark::State& state) {
  if (!std::filesystem::exists(kVwDbc)) {
    state.SkipWithError("shared DBC data not found");
    return;
  }
  DbcCodec codec(ddc::can::load_dbc(kVwDbc));
  const CanFrame frame = CanFrame::make(253, std::vector<std::uint8_t>{0x5A, 0x13, 0x37, 0x42, 0x10, 0x27, 0xAA, 0x55});
  DecodedFrame out;
  codec.decode(frame, out);
  state.counters["signals"] = static_cast<double>(out.values.size());
  for (auto _ : state) {
    codec.decode(frame, out);
    benchmark::DoNotOptimize(out.values.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DecodeMultiSignalFrame);

void BM_ParseVwMqbDbc(benchmark::State& state) {
  if (!std::filesystem::exists(kVwDbc)) {
    state.SkipWithError("shared DBC data not found");
    return;
  }
  for (auto _ : state) {
    const ddc::can::DbcDatabase db = ddc::can::load_dbc(kVwDbc);
    benchmark::DoNotOptimize(db.messages.data());
  }
}
BENCHMARK(BM_ParseVwMqbDbc)->Unit(benchmark::kMillisecond);

// The largest file of the shared folder (FORD_CADS_64.dbc, 7289 lines, with quirks the parser
// reads around), so the quirk handling is timed too.
std::string largest_shared_dbc() {
  const std::string dir = std::string(DDC_SHARED_DATA_DIR) + "/dbc";
  std::string largest;
  std::uintmax_t largest_size = 0;
  if (!std::filesystem::is_directory(dir)) return largest;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".dbc" && entry.file_size() > largest_size) {
      largest_size = entry.file_size();
      largest = entry.path().string();
    }
  }
  return largest;
}

void BM_ParseLargestSharedDbc(benchmark::State& state) {
  const std::string path = largest_shared_dbc();
  if (path.empty()) {
    state.SkipWithError("shared DBC data not found");
    return;
  }
  state.SetLabel(std::filesystem::path(path).filename().string());
  for (auto _ : state) {
    const ddc::can::DbcDatabase db = ddc::can::load_dbc(path);
    benchmark::DoNotOptimize(db.messages.data());
  }
}
BENCHMARK(BM_ParseLargestSharedDbc)->Unit(benchmark::kMillisecond);

void BM_CandumpParseLine(benchmark::State& state) {
  for (auto _ : state) {
    auto r = ddc::can::parse_candump_line("(1700000000.123456) can0 1A0#04D20583");
    benchmark::DoNotOptimize(r.frame.data.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CandumpParseLine);

}  // namespace

BENCHMARK_MAIN();
