#include "ddc/can/checks.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>

namespace ddc::can {
namespace {

std::uint32_t id_byte_sum(std::uint32_t id) {
  return (id & 0xFFU) + ((id >> 8) & 0xFFU) + ((id >> 16) & 0xFFU) + ((id >> 24) & 0xFFU);
}

std::uint32_t payload_sum(std::span<const std::uint8_t> payload, std::size_t skip) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < payload.size(); ++i) {
    if (i != skip) sum += payload[i];
  }
  return sum;
}

std::string where(std::string_view source, const YAML::Node& node) {
  return std::string(source) + ":" + std::to_string(node.Mark().line + 1);
}

std::string scalar(const YAML::Node& entry, const char* key, std::string_view source) {
  const YAML::Node value = entry[key];
  if (!value) return {};
  if (!value.IsScalar()) throw CheckConfigError(where(source, value) + ": '" + key + "' must be a string");
  return value.as<std::string>();
}

}  // namespace

ChecksumAlgorithm parse_checksum_algorithm(std::string_view name) {
  if (name == "none") return ChecksumAlgorithm::kNone;
  if (name == "sum8_xor") return ChecksumAlgorithm::kSum8Xor;
  if (name == "toyota_sum") return ChecksumAlgorithm::kToyotaSum;
  throw CheckConfigError("unknown checksum algorithm '" + std::string(name) +
                         "' (expected none, sum8_xor or toyota_sum)");
}

std::string_view to_string(ChecksumAlgorithm algorithm) {
  switch (algorithm) {
    case ChecksumAlgorithm::kNone: return "none";
    case ChecksumAlgorithm::kSum8Xor: return "sum8_xor";
    case ChecksumAlgorithm::kToyotaSum: return "toyota_sum";
  }
  return "?";
}

std::uint8_t compute_checksum(ChecksumAlgorithm algorithm, std::uint32_t id,
                              std::span<const std::uint8_t> payload, std::size_t checksum_byte) {
  switch (algorithm) {
    case ChecksumAlgorithm::kNone:
      return 0;
    case ChecksumAlgorithm::kSum8Xor:
      return static_cast<std::uint8_t>(0xFFU ^ ((payload_sum(payload, checksum_byte) + id_byte_sum(id)) & 0xFFU));
    case ChecksumAlgorithm::kToyotaSum:
      return static_cast<std::uint8_t>(
          (payload.size() + id_byte_sum(id) + payload_sum(payload, checksum_byte)) & 0xFFU);
  }
  return 0;
}

std::vector<CheckConfig> parse_check_config(std::string_view yaml_text, std::string_view source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw CheckConfigError(std::string(source_name) + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap() || !root["checks"]) {
    throw CheckConfigError(std::string(source_name) + ":1: expected a map with key 'checks'");
  }
  for (const auto& kv : root) {
    if (kv.first.as<std::string>() != "checks") {
      throw CheckConfigError(where(source_name, kv.first) + ": unknown key '" + kv.first.as<std::string>() + "'");
    }
  }
  const YAML::Node list = root["checks"];
  if (!list.IsSequence()) throw CheckConfigError(where(source_name, list) + ": 'checks' must be a list");

  std::vector<CheckConfig> checks;
  for (const YAML::Node& entry : list) {
    const std::string at = where(source_name, entry);
    if (!entry.IsMap()) throw CheckConfigError(at + ": each check must be a map");
    for (const auto& kv : entry) {
      const std::string key = kv.first.as<std::string>();
      if (key != "message" && key != "counter_signal" && key != "checksum_signal" && key != "checksum") {
        throw CheckConfigError(where(source_name, kv.first) + ": unknown key '" + key +
                               "' (expected message, counter_signal, checksum_signal, checksum)");
      }
    }
    CheckConfig c;
    c.origin = at;
    c.message = scalar(entry, "message", source_name);
    if (c.message.empty()) throw CheckConfigError(at + ": check without 'message'");
    c.counter_signal = scalar(entry, "counter_signal", source_name);
    c.checksum_signal = scalar(entry, "checksum_signal", source_name);
    const std::string algorithm = scalar(entry, "checksum", source_name);
    try {
      c.checksum = parse_checksum_algorithm(algorithm.empty() ? "none" : algorithm);
    } catch (const CheckConfigError& e) {
      throw CheckConfigError(where(source_name, entry["checksum"]) + ": " + e.what());
    }
    if (c.checksum_signal.empty() != (c.checksum == ChecksumAlgorithm::kNone)) {
      throw CheckConfigError(at + ": message " + c.message +
                             ": 'checksum_signal' and 'checksum' must be given together");
    }
    checks.push_back(std::move(c));
  }
  return checks;
}

std::vector<CheckConfig> load_check_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CheckConfigError(path + ": cannot open check config");
  std::stringstream text;
  text << in.rdbuf();
  return parse_check_config(text.str(), path);
}

}  // namespace ddc::can
