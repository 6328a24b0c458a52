#pragma once
/// @file
/// The controller's parameters — PID1, PID2, Random and DDC gains, the command limits and the
/// control rate — declared once, so that ddc_experiment and the controller node read the same
/// keys, defaults, ranges and descriptions from config/controller.yaml.

#include <stdexcept>
#include <string>
#include <vector>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/control/random_explorer.hpp"
#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/controller/active_explorer.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/controller/ddc_controller.hpp"
#include "ddc/controller/predictive_mode.hpp"
#include "ddc/controller/safety.hpp"

namespace ddc::controller {

/// Node name of the controller in parameter files.
inline constexpr const char* kControllerNodeName = "controller";

/// Every controller parameter, typed. The shared command limits and period are already copied
/// into each controller's own params (pid1.u_min_deg = u_min_deg, …).
struct ControllerParams {
  double control_rate_hz = 5.0;  ///< control ticks per second (DESIGN §5: t_interval = 0.2 s)
  double u_min_deg = 0.0;        ///< ankle pitch command lower limit [deg]
  double u_max_deg = 50.0;       ///< ankle pitch command upper limit [deg]
  control::Pid1Params pid1;
  control::Pid2Params pid2;
  control::RandomExplorerParams random;
  DdcParams ddc;
  PredictiveModeParams predictive;  ///< modes spc and deepc (issue 17)

  double control_period_s() const { return 1.0 / control_rate_hz; }
};

/// Mode `scheduled` (beyond the paper): the target schedule and the command restarts of
/// control::ScheduledExplorer; its Random rule is the node's `random.*`. Parameter names
/// "schedule.*", as ddc_experiment's "exploration.schedule.*"; defaults = control's.
struct ScheduledModeParams {
  control::TargetScheduleParams schedule;  ///< levels, dwell, rest, budget_s, seed
  /// Command back to random.initial_deg at the first tick of each rest segment.
  /// (= control::ScheduledExplorerParams's default, as the next; a unit test checks both.)
  bool release_at_rest = true;
  /// Command restart at a level: random.initial_deg + this · level [deg per km/h]; >= 0.
  double level_start_deg_per_kmh = 1.5;
  /// Mode `active` (issue 12 item 3): where it goes ("active.*"; enabled and fraction unused:
  /// the whole budget is active, with the model the node has loaded).
  ActiveAcquisitionParams active;
  double active_budget_s = 20.0;  ///< "active.budget_s": length of mode active [s]; then idle
};

/// The explorer's parameters: @p random (the node's random.*, with the shared limits) driven
/// by @p scheduled.
control::ScheduledExplorerParams scheduled_explorer_params(const control::RandomExplorerParams& random,
                                                           const ScheduledModeParams& scheduled);

/// The parameters only the controller node has (mode, target, model, safety, schedule), in
/// the same parameter file (config/controller.yaml) as the gains.
struct ControllerNodeParams {
  std::string mode = "idle";      ///< idle | random | pid1 | pid2 | ddc | scheduled
  double target_kmh = 0.0;        ///< constant target until a profile arrives [km/h]
  double target_max_kmh = 20.0;   ///< highest target accepted from any source [km/h]
  std::string model_file;         ///< loaded at configure when not empty
  std::string joint_name = "ankle_pitch";
  double safety_rate_hz = 50.0;   ///< staleness checks and release-ramp updates [Hz]
  SafetyParams safety;            ///< timeouts, release rate, arm_on_activate (u_min_deg unset)
  ScheduledModeParams scheduled;  ///< mode scheduled ("schedule.*")
};

/// Declares every parameter ("control_rate_hz", "pid1.kp", "ddc.alpha", …) on @p store with
/// its type, range and description, and returns the values (defaults, or the store's
/// overrides). @throws core::ParameterError for an override of the wrong type or out of range
/// (naming the parameter, value and source); control::ControlError if the combination is
/// invalid (e.g. u_min_deg >= u_max_deg), checked once all are declared.
ControllerParams declare_controller_params(core::ParameterStore& store);

/// Declares the same parameters without checking their combination (a node's constructor;
/// its configure calls controller_params_from()). @throws core::ParameterError as above.
void declare_controller_parameters(core::ParameterStore& store);
/// Reads the parameters declare_controller_parameters() declared and checks their combination.
/// @throws control::ControlError naming the parameter and value; core::ParameterError if one
///         is not declared.
ControllerParams controller_params_from(const core::ParameterStore& store);

/// Declares the node-only parameters ("mode", "target_kmh", "stale_timeout_s", …) with type,
/// range and description. @throws core::ParameterError for a bad override.
void declare_controller_node_parameters(core::ParameterStore& store);
/// Reads and checks them. @throws control::ControlError naming the parameter and value (an
/// unknown mode, target_kmh above target_max_kmh, an empty joint_name, a schedule that
/// control::TargetScheduleParams::validate rejects, e.g. "schedule.dwell_min_s = 5: must be
/// <= schedule.dwell_max_s", or a level above target_max_kmh).
ControllerNodeParams controller_node_params_from(const core::ParameterStore& store);

/// Reads the `controller` node's entries of a ROS 2-format parameter file, then those of each
/// @p overlays file in order (a later value of a key wins; e.g. config/ddc_best.yaml). The node-only keys
/// are checked too (so a typo there is caught) but not returned.
/// @throws core::ParameterFileError for a malformed file; core::ParameterError for an unknown
///         key (naming it and its file:line), a wrong type or a value out of range.
ControllerParams load_controller_params(const std::string& path,
                                        const std::vector<std::string>& overlays = {});

}  // namespace ddc::controller
