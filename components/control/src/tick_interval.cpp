#include "ddc/control/tick_interval.hpp"

#include <cmath>

#include "checks.hpp"

namespace ddc::control {

double TickInterval::advance(double time_s, double nominal_dt_s) {
  if (!std::isfinite(time_s)) detail::fail(owner_ + ": ctx.time_s", time_s, "must be finite");
  if (!last_time_s_) {
    last_time_s_ = time_s;
    return nominal_dt_s;
  }
  const double dt_s = time_s - *last_time_s_;
  if (!(dt_s > 0)) {
    detail::fail(owner_ + ": ctx.time_s", time_s,
                 "must be after the previous tick (" + detail::format_value(*last_time_s_) + ")");
  }
  last_time_s_ = time_s;
  return dt_s;
}

}  // namespace ddc::control
