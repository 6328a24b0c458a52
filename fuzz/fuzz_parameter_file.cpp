// Bytes → a ROS 2-format parameter file (--params-file) for a node named "controller": the
// YAML loader (its in-memory entry point, which the file loader calls), then declarations of
// every parameter type with ranges, a read-only one and an on-set veto (fuzz_parameters.hpp)
// that apply the file's overrides as a node's constructor does, and the same bytes (their
// first 512) as one `-p name:=value` value.
// Properties: no crash, no sanitizer report, and only the documented errors:
// ParameterFileError from the loader, ParameterError from the declarations.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/core/parameter_file.hpp"
#include "ddc/core/parameters.hpp"
#include "fuzz_parameters.hpp"

namespace {

constexpr const char* kNodeName = "controller";

void fuzz_file(const std::uint8_t* data, std::size_t size) {
  // From memory: load_parameter_file() reads the file and hands its text to this same function.
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<ddc::core::ParameterOverride> overrides;
  try {
    overrides = ddc::core::parse_parameter_text(text, "params.yaml", kNodeName);
  } catch (const ddc::core::ParameterFileError&) {
    return;
  }
  ddc::core::ParameterStore store(kNodeName);
  store.set_overrides(std::move(overrides));
  try {
    const ddc::core::CallbackHandle veto = ddc::fuzz::declare_fuzz_parameters(store);
  } catch (const ddc::core::ParameterError&) {
  }
  (void)store.unused_overrides();
}

/// A `-p` value is one command-line word: its first kMaxArgumentBytes bytes are plenty for every
/// path of the value parser (scalars, quoting, flow sequences), and the file part above still
/// takes the whole input. Parsing kilobytes of YAML twice more per input only slowed the fuzzer.
constexpr std::size_t kMaxArgumentBytes = 512;

void fuzz_argument(const std::uint8_t* data, std::size_t size) {
  const std::string value(reinterpret_cast<const char*>(data), std::min(size, kMaxArgumentBytes));
  try {
    (void)ddc::core::parse_yaml_value(value);
  } catch (const ddc::core::ParameterFileError&) {
  }
  const std::string argument = "target_kmh:=" + value;
  const char* argv[] = {"controller", "--ros-args", "-p", argument.c_str()};
  try {
    (void)ddc::core::parse_parameter_args(4, argv, kNodeName);
  } catch (const ddc::core::ParameterFileError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz_file(data, size);
  fuzz_argument(data, size);
  return 0;
}
