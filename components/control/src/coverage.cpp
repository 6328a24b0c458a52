#include "ddc/control/coverage.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "checks.hpp"
#include "ddc/control/controller.hpp"

namespace ddc::control {
namespace {

void validate_edges(const std::string& name, const std::vector<double>& edges) {
  if (edges.size() < 2) {
    throw ControlError(name + " has " + std::to_string(edges.size()) +
                       " edges: needs >= 2 (one bin)");
  }
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const std::string item = name + "[" + std::to_string(i) + "]";
    detail::require_finite(item, edges[i]);
    if (i > 0 && !(edges[i] > edges[i - 1])) {
      detail::fail(item, edges[i],
                   "must be > " + name + "[" + std::to_string(i - 1) + "] (" +
                       detail::format_value(edges[i - 1]) + ")");
    }
  }
}

Histogram empty_histogram(const std::vector<double>& edges) {
  return {edges, std::vector<long>(edges.size() - 1, 0), 0, 0};
}

void add(Histogram& h, double value) {
  if (value < h.edges.front()) {
    ++h.below;
  } else if (value > h.edges.back()) {
    ++h.above;
  } else {
    // First edge greater than the value; the top edge itself goes into the last bin.
    const auto upper = std::upper_bound(h.edges.begin(), h.edges.end(), value);
    const auto bin =
        std::min<std::ptrdiff_t>(upper - h.edges.begin() - 1, std::ssize(h.counts) - 1);
    ++h.counts[static_cast<std::size_t>(bin)];
  }
}

std::string yaml_list(const auto& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ", ";
    if constexpr (std::is_floating_point_v<std::decay_t<decltype(values[i])>>) {
      out += detail::format_value(values[i]);
    } else {
      out += std::to_string(values[i]);
    }
  }
  return out + "]";
}

void yaml_histogram(std::ostringstream& out, const std::string& pad, const std::string& key,
                    const Histogram& h) {
  out << pad << key << ":\n";
  out << pad << "  edges: " << yaml_list(h.edges) << "\n";
  out << pad << "  counts: " << yaml_list(h.counts) << "\n";
  out << pad << "  below: " << h.below << "\n";
  out << pad << "  above: " << h.above << "\n";
}

std::string bin_label(const Histogram& h, std::size_t i) {
  const bool last = i + 1 == h.counts.size();
  std::ostringstream label;  // not string +: GCC 12 warns falsely (-Wrestrict) on that
  label << '[' << detail::format_value(h.edges[i]) << ", " << detail::format_value(h.edges[i + 1])
        << (last ? ']' : ')');
  return label.str();
}

}  // namespace

long Histogram::total() const {
  long sum = below + above;
  for (const long c : counts) sum += c;
  return sum;
}

void CoverageParams::validate() const {
  validate_edges("coverage.speed_edges_kmh", speed_edges_kmh);
  validate_edges("coverage.command_edges_deg", command_edges_deg);
  if (horizon < 1) detail::fail("coverage.horizon", horizon, "must be >= 1");
  if (history_ticks < 0) detail::fail("coverage.history_ticks", history_ticks, "must be >= 0");
}

Coverage coverage(std::span<const double> speed_kmh, std::span<const double> command_deg,
                  const CoverageParams& params) {
  params.validate();
  if (speed_kmh.size() != command_deg.size()) {
    throw ControlError("coverage: " + std::to_string(speed_kmh.size()) + " speeds and " +
                       std::to_string(command_deg.size()) + " commands: must be equal");
  }
  Coverage c;
  c.rows = std::ssize(speed_kmh);
  c.speed_kmh = empty_histogram(params.speed_edges_kmh);
  c.window_speed_kmh = empty_histogram(params.speed_edges_kmh);
  c.command_deg = empty_histogram(params.command_edges_deg);
  for (std::size_t r = 0; r < speed_kmh.size(); ++r) {
    detail::require_finite("coverage: speed_kmh[" + std::to_string(r) + "]", speed_kmh[r]);
    detail::require_finite("coverage: command_deg[" + std::to_string(r) + "]", command_deg[r]);
    add(c.speed_kmh, speed_kmh[r]);
    add(c.command_deg, command_deg[r]);
  }
  const long last_window = c.rows - params.horizon;  // exclusive
  for (long t = params.history_ticks; t < last_window; ++t) {
    add(c.window_speed_kmh, speed_kmh[static_cast<std::size_t>(t)]);
    ++c.windows;
  }
  return c;
}

std::string Coverage::to_text() const {
  std::ostringstream out;
  out << "rows " << rows << ", windows " << windows << "\n";
  char line[96];
  out << "speed [km/h]        rows  windows\n";
  for (std::size_t i = 0; i < speed_kmh.counts.size(); ++i) {
    std::snprintf(line, sizeof line, "%-16s %7ld  %7ld\n", bin_label(speed_kmh, i).c_str(),
                  speed_kmh.counts[i], window_speed_kmh.counts[i]);
    out << line;
  }
  std::snprintf(line, sizeof line, "%-16s %7ld  %7ld\n%-16s %7ld  %7ld\n", "below", speed_kmh.below,
                window_speed_kmh.below, "above", speed_kmh.above, window_speed_kmh.above);
  out << line;
  out << "command [deg]       rows\n";
  for (std::size_t i = 0; i < command_deg.counts.size(); ++i) {
    std::snprintf(line, sizeof line, "%-16s %7ld\n", bin_label(command_deg, i).c_str(),
                  command_deg.counts[i]);
    out << line;
  }
  std::snprintf(line, sizeof line, "%-16s %7ld\n%-16s %7ld\n", "below", command_deg.below, "above",
                command_deg.above);
  out << line;
  return out.str();
}

std::string Coverage::to_yaml(int indent) const {
  const std::string pad(static_cast<std::size_t>(std::max(indent, 0)), ' ');
  std::ostringstream out;
  out << pad << "rows: " << rows << "\n";
  out << pad << "windows: " << windows << "\n";
  yaml_histogram(out, pad, "speed_kmh", speed_kmh);
  yaml_histogram(out, pad, "command_deg", command_deg);
  yaml_histogram(out, pad, "window_speed_kmh", window_speed_kmh);
  return out.str();
}

}  // namespace ddc::control
