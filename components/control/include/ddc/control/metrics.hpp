#pragma once
/// @file
/// Tracking metrics of one run against a constant target (DESIGN §5 "Metric").
/// Every function throws ControlError on spans of unequal length, empty input, non-finite
/// samples, time stamps that do not strictly increase, target_kmh <= 0 or band_fraction <= 0.

#include <optional>
#include <span>

namespace ddc::control {

/// T_conv(A): the first sample time from which |v − v_target| <= A·v_target holds (edges
/// inclusive) at every sample up to the end of the run.
/// @param t_s           sample times [s]; the result is on this clock, so pass time since the
///                      target was applied
/// @param v_kmh         measured velocity at each sample [km/h]
/// @param target_kmh    constant target [km/h], > 0
/// @param band_fraction A as a fraction (0.2 for 20 %), > 0
/// @return nullopt when the last sample is outside the band (never converged). A run that
///         enters the band only at its last sample converged at that sample's time: the
///         definition asks only that the run end inside the band.
std::optional<double> t_conv(std::span<const double> t_s, std::span<const double> v_kmh,
                             double target_kmh, double band_fraction);

/// Overshoot [% of target] = max_k(v_k − v_target) / v_target · 100 over the whole run;
/// 0 if v never exceeds the target.
double overshoot_pct(std::span<const double> v_kmh, double target_kmh);

/// RMS of v − v_target [km/h] over the samples from T_conv (inclusive) to the end;
/// nullopt when t_conv() is nullopt. Arguments as for t_conv().
std::optional<double> rms_after_convergence_kmh(std::span<const double> t_s,
                                                std::span<const double> v_kmh, double target_kmh,
                                                double band_fraction);

/// Command total variation Σ_k |u_k − u_{k−1}| [deg]; 0 for fewer than two samples
/// (an empty span is allowed here).
double total_variation(std::span<const double> u_deg);

}  // namespace ddc::control
