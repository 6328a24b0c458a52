#pragma once
/// @file
/// The controller's parameters — PID1, PID2, Random and DDC gains, the command limits and the
/// control rate — declared once, so that ddc_experiment and the controller node read the same
/// keys, defaults, ranges and descriptions from config/controller.yaml.

#include <stdexcept>
#include <string>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/control/random_explorer.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/controller/ddc_controller.hpp"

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

  double control_period_s() const { return 1.0 / control_rate_hz; }
};

/// Declares every parameter ("control_rate_hz", "pid1.kp", "ddc.alpha", …) on @p store with
/// its type, range and description, and returns the values (defaults, or the store's
/// overrides). @throws core::ParameterError for an override of the wrong type or out of range
/// (naming the parameter, value and source); control::ControlError if the combination is
/// invalid (e.g. u_min_deg >= u_max_deg).
ControllerParams declare_controller_params(core::ParameterStore& store);

/// Reads the `controller` node's entries of a ROS 2-format parameter file.
/// @throws core::ParameterFileError for a malformed file; core::ParameterError for an unknown
///         key (naming it and its file:line), a wrong type or a value out of range.
ControllerParams load_controller_params(const std::string& path);

}  // namespace ddc::controller
