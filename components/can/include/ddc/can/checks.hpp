#pragma once
/// @file checks.hpp
/// @brief Which message carries which rolling counter and checksum, and the checksum algorithms.
///
/// Checks live outside the DBC on purpose: they are the receiver's policy, and they must also
/// apply to vendor databases that we do not edit (opendbc likewise keeps them in code).

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ddc::can {

/// Bad check configuration (file, unknown algorithm, names not in the database).
class CheckConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ChecksumAlgorithm {
  kNone,
  /// COMS (this project's definition): 0xFF XOR ((sum of the payload bytes except the checksum
  /// byte + the four bytes of the frame id) mod 256). The XOR keeps an all-zero frame from
  /// carrying a valid checksum, so a stuck transmitter is caught.
  kSum8Xor,
  /// Toyota, as opendbc computes it: (payload length + the bytes of the frame id + the payload
  /// bytes except the checksum byte) mod 256. The checksum byte is the last byte on Toyota.
  kToyotaSum,
};

/// "none", "sum8_xor", "toyota_sum" → algorithm; throws CheckConfigError for other names.
ChecksumAlgorithm parse_checksum_algorithm(std::string_view name);
std::string_view to_string(ChecksumAlgorithm algorithm);

/// The checksum of `payload` for frame `id`, skipping the byte at `checksum_byte`.
std::uint8_t compute_checksum(ChecksumAlgorithm algorithm, std::uint32_t id,
                              std::span<const std::uint8_t> payload, std::size_t checksum_byte);

/// Per-message rolling counter and checksum (either may be empty / kNone).
struct CheckConfig {
  std::string message;          ///< DBC message name
  std::string counter_signal;   ///< rolling counter signal; empty = no counter check
  std::string checksum_signal;  ///< 8-bit byte-aligned checksum signal; empty = none
  ChecksumAlgorithm checksum = ChecksumAlgorithm::kNone;
  std::string origin;           ///< "file:line" where this entry was read, for error messages
};

/// Reads a checks YAML file:
/// @code
/// checks:
///   - message: COMS_WHEEL_SPEED
///     counter_signal: WHEEL_SPEED_COUNTER
///     checksum_signal: WHEEL_SPEED_CHECKSUM
///     checksum: sum8_xor
/// @endcode
/// Throws CheckConfigError "path:line: ..." for unknown keys, missing names, bad algorithms.
std::vector<CheckConfig> load_check_config(const std::string& path);
/// The same, from YAML text (source_name appears in error messages).
std::vector<CheckConfig> parse_check_config(std::string_view yaml_text, std::string_view source_name);

}  // namespace ddc::can
