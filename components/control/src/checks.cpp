#include "checks.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include "ddc/control/controller.hpp"

namespace ddc::control::detail {

std::string format_value(double value) {
  std::array<char, 32> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return ec == std::errc{} ? std::string(buffer.data(), end) : std::string("?");
}

void fail(std::string_view name, double value, std::string_view reason) {
  throw ControlError(std::string(name) + " = " + format_value(value) + ": " + std::string(reason));
}

void require_finite(std::string_view name, double value) {
  if (!std::isfinite(value)) fail(name, value, "must be finite");
}

void require_non_negative(std::string_view name, double value) {
  require_finite(name, value);
  if (value < 0) fail(name, value, "must be >= 0");
}

void require_positive(std::string_view name, double value) {
  require_finite(name, value);
  if (value <= 0) fail(name, value, "must be > 0");
}

void require_ordered(std::string_view lower_name, double lower, std::string_view upper_name,
                     double upper, bool allow_equal) {
  require_finite(lower_name, lower);
  require_finite(upper_name, upper);
  if (lower < upper || (allow_equal && lower == upper)) return;
  fail(lower_name, lower,
       std::string(allow_equal ? "must be <= " : "must be < ") + std::string(upper_name) + " (" +
           format_value(upper) + ")");
}

void require_within(std::string_view name, double value, double lower, double upper) {
  require_finite(name, value);
  if (value < lower || value > upper) {
    fail(name, value, "must be in [" + format_value(lower) + ", " + format_value(upper) + "]");
  }
}

void check_context(std::string_view owner, const ControlContext& ctx) {
  // Messages are built only on failure: this runs every control tick.
  const auto require = [owner](std::string_view field, double value) {
    if (!std::isfinite(value))
      fail(std::string(owner) + ": ctx." + std::string(field), value, "must be finite");
  };
  require("time_s", ctx.time_s);
  require("state.speed_kmh", ctx.state.speed_kmh);
  require("state.accel_mps2", ctx.state.accel_mps2);
  require("state.ankle_deg", ctx.state.ankle_deg);
  require("state.ankle_vel_dps", ctx.state.ankle_vel_dps);
  require("last_command_deg", ctx.last_command_deg);
  if (ctx.target_kmh.empty()) {
    throw ControlError(std::string(owner) + ": ctx.target_kmh is empty: needs >= 1 value");
  }
  for (std::size_t k = 0; k < ctx.target_kmh.size(); ++k) {
    if (!std::isfinite(ctx.target_kmh[k]))
      require("target_kmh[" + std::to_string(k) + "]", ctx.target_kmh[k]);
  }
}

}  // namespace ddc::control::detail
