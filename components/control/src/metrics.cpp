#include "ddc/control/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "checks.hpp"
#include "ddc/control/controller.hpp"

namespace ddc::control {

namespace {

void check_samples(std::string_view metric, std::string_view name, std::span<const double> values) {
  if (values.empty())
    throw ControlError(std::string(metric) + ": " + std::string(name) + " is empty");
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) {
      detail::fail(std::string(metric) + ": " + std::string(name) + "[" + std::to_string(k) + "]",
                   values[k], "must be finite");
    }
  }
}

void check_target(std::string_view metric, double target_kmh) {
  detail::require_positive(std::string(metric) + ": target_kmh", target_kmh);
}

void check_trace(std::string_view metric, std::span<const double> t_s,
                 std::span<const double> v_kmh, double target_kmh, double band_fraction) {
  if (t_s.size() != v_kmh.size()) {
    throw ControlError(std::string(metric) + ": t_s has " + std::to_string(t_s.size()) +
                       " samples but v_kmh has " + std::to_string(v_kmh.size()));
  }
  check_samples(metric, "t_s", t_s);
  check_samples(metric, "v_kmh", v_kmh);
  for (std::size_t k = 1; k < t_s.size(); ++k) {
    if (!(t_s[k] > t_s[k - 1])) {
      detail::fail(std::string(metric) + ": t_s[" + std::to_string(k) + "]", t_s[k],
                   "must be after t_s[" + std::to_string(k - 1) + "] (" +
                       detail::format_value(t_s[k - 1]) + ")");
    }
  }
  check_target(metric, target_kmh);
  detail::require_positive(std::string(metric) + ": band_fraction", band_fraction);
}

/// Index of the first sample of the final in-band stretch; nullopt if the last is outside.
std::optional<std::size_t> convergence_index(std::span<const double> v_kmh, double target_kmh,
                                             double band_fraction) {
  const double band_kmh = band_fraction * target_kmh;
  std::size_t first_inside = v_kmh.size();
  while (first_inside > 0 && std::abs(v_kmh[first_inside - 1] - target_kmh) <= band_kmh) {
    --first_inside;
  }
  if (first_inside == v_kmh.size()) return std::nullopt;
  return first_inside;
}

}  // namespace

std::optional<double> t_conv(std::span<const double> t_s, std::span<const double> v_kmh,
                             double target_kmh, double band_fraction) {
  check_trace("t_conv", t_s, v_kmh, target_kmh, band_fraction);
  const auto index = convergence_index(v_kmh, target_kmh, band_fraction);
  if (!index) return std::nullopt;
  return t_s[*index];
}

double overshoot_pct(std::span<const double> v_kmh, double target_kmh) {
  check_samples("overshoot_pct", "v_kmh", v_kmh);
  check_target("overshoot_pct", target_kmh);
  double max_excess_kmh = 0;
  for (const double v : v_kmh) max_excess_kmh = std::max(max_excess_kmh, v - target_kmh);
  return max_excess_kmh / target_kmh * 100.0;
}

std::optional<double> rms_after_convergence_kmh(std::span<const double> t_s,
                                                std::span<const double> v_kmh, double target_kmh,
                                                double band_fraction) {
  check_trace("rms_after_convergence_kmh", t_s, v_kmh, target_kmh, band_fraction);
  const auto index = convergence_index(v_kmh, target_kmh, band_fraction);
  if (!index) return std::nullopt;
  double sum_sq_kmh2 = 0;
  for (std::size_t k = *index; k < v_kmh.size(); ++k) {
    const double error_kmh = v_kmh[k] - target_kmh;
    sum_sq_kmh2 += error_kmh * error_kmh;
  }
  return std::sqrt(sum_sq_kmh2 / static_cast<double>(v_kmh.size() - *index));
}

double total_variation(std::span<const double> u_deg) {
  for (std::size_t k = 0; k < u_deg.size(); ++k) {
    if (!std::isfinite(u_deg[k])) {
      detail::fail("total_variation: u_deg[" + std::to_string(k) + "]", u_deg[k], "must be finite");
    }
  }
  double total_deg = 0;
  for (std::size_t k = 1; k < u_deg.size(); ++k) total_deg += std::abs(u_deg[k] - u_deg[k - 1]);
  return total_deg;
}

}  // namespace ddc::control
