#include "ddc/controller/mode.hpp"

namespace ddc::controller {
namespace {
constexpr Mode kModes[] = {Mode::kIdle, Mode::kRandom, Mode::kPid1, Mode::kPid2, Mode::kDdc,
                           Mode::kScheduled, Mode::kSpc, Mode::kDeepc, Mode::kActive};
}  // namespace

std::string_view mode_name(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kRandom:
      return "random";
    case Mode::kPid1:
      return "pid1";
    case Mode::kPid2:
      return "pid2";
    case Mode::kDdc:
      return "ddc";
    case Mode::kScheduled:
      return "scheduled";
    case Mode::kSpc:
      return "spc";
    case Mode::kDeepc:
      return "deepc";
    case Mode::kActive:
      return "active";
  }
  return "idle";
}

std::optional<Mode> parse_mode(std::string_view name) {
  for (Mode mode : kModes) {
    if (mode_name(mode) == name) return mode;
  }
  return std::nullopt;
}

}  // namespace ddc::controller
