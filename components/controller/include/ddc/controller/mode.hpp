#pragma once
/// @file
/// The controller node's modes (the `mode` parameter and ControllerStatus::mode).

#include <cstdint>
#include <optional>
#include <string_view>

namespace ddc::controller {

/// The controller's modes. kIdle commands u_min (through the release ramp); the others step
/// their control::Controller (ddc only with a model). kScheduled is the paper's Random rule
/// driven by a target schedule (control::ScheduledExplorer, beyond the paper); it switches
/// itself to kIdle when its budget is over. kSpc and kDeepc (issue 17) step the predictive
/// controllers built from the data file (predictive.data_file); without data they refuse.
/// kActive (issue 12 item 3) explores where the loaded model (an ensemble) disagrees most, near
/// active.targets_kmh (controller::ActiveExplorer), for active.budget_s, then goes idle; without
/// an ensemble model it refuses.
enum class Mode : std::uint8_t { kIdle, kRandom, kPid1, kPid2, kDdc, kScheduled, kSpc, kDeepc, kActive };

/// Every mode's name, for messages: "idle, random, pid1, pid2, ddc, scheduled, spc, deepc, active".
inline constexpr const char* kModeNames = "idle, random, pid1, pid2, ddc, scheduled, spc, deepc, active";

/// "idle", "random", "pid1", "pid2", "ddc", "scheduled", "spc", "deepc", "active".
std::string_view mode_name(Mode mode);
/// The mode of @p name, or std::nullopt.
std::optional<Mode> parse_mode(std::string_view name);

}  // namespace ddc::controller
