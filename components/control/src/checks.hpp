#pragma once
// Validation helpers shared by the params structs, the controllers and the metrics. Every
// message has the form "<name> = <value>: <reason>" so the node can pass it on unchanged.

#include <string>
#include <string_view>

namespace ddc::control {
struct ControlContext;
}

namespace ddc::control::detail {

/// Shortest text that reads back as the same double ("-1", "0.2", "nan").
std::string format_value(double value);

[[noreturn]] void fail(std::string_view name, double value, std::string_view reason);

void require_finite(std::string_view name, double value);
void require_non_negative(std::string_view name, double value);  // finite and >= 0
void require_positive(std::string_view name, double value);      // finite and > 0
/// lower < upper, both finite; the message names the lower field.
void require_ordered(std::string_view lower_name, double lower, std::string_view upper_name,
                     double upper, bool allow_equal);
/// lower <= value <= upper, value finite.
void require_within(std::string_view name, double value, double lower, double upper);

/// Finite state, last command and time; a non-empty, finite target horizon.
void check_context(std::string_view owner, const ControlContext& ctx);

}  // namespace ddc::control::detail
