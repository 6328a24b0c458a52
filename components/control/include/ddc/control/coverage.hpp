#pragma once
/// @file
/// How well a recorded stream covers the operating range: histograms of the speed and the
/// command over the rows, and of the training windows by the speed of their initial state
/// (the reference study: "the speed coverage of the data, not only its amount, limits the
/// model"). Printable as a table and as YAML text for a dataset's metadata.

#include <span>
#include <string>
#include <vector>

namespace ddc::control {

/// Counts over bins [edges[i], edges[i+1]) (the last bin also holds edges.back()), plus the
/// values below the first and above the last edge.
struct Histogram {
  std::vector<double> edges;  ///< >= 2, strictly increasing
  std::vector<long> counts;   ///< edges.size() − 1
  long below = 0;
  long above = 0;
  long total() const;
  bool operator==(const Histogram&) const = default;
};

/// Bins and the window rule. Names in messages carry the prefix "coverage.".
struct CoverageParams {
  /// Speed bands [km/h]: standstill, creep, then the speeds that matter.
  std::vector<double> speed_edges_kmh = {0.0, 0.5, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0};
  /// Command bins [deg] over the limits [0°, 50°].
  std::vector<double> command_edges_deg = {0.0,  5.0,  10.0, 15.0, 20.0, 25.0,
                                           30.0, 35.0, 40.0, 45.0, 50.0};
  /// N: window t exists for history_ticks <= t < rows − horizon (as ddcnet::make_windows).
  int horizon = 30;
  /// max(K, M) of the state layout the windows are for (0 = the paper's state).
  int history_ticks = 0;
  /// @throws ControlError naming the field and value.
  void validate() const;
};

struct Coverage {
  long rows = 0;
  long windows = 0;
  Histogram speed_kmh;         ///< every row's velocity
  Histogram command_deg;       ///< every row's command
  Histogram window_speed_kmh;  ///< each window's v_t (the speed its initial state holds)

  /// Human-readable table (one line per bin).
  std::string to_text() const;
  /// A YAML mapping (keys rows, windows, speed_kmh, command_deg, window_speed_kmh; each
  /// histogram with edges, counts, below, above), every line prefixed by `indent` spaces so
  /// it can be nested under a key of a metadata file. Numbers round-trip exactly.
  std::string to_yaml(int indent = 0) const;
};

/// Coverage of a stream given its velocity and command columns (equal lengths, finite).
/// @throws ControlError on unequal lengths, a non-finite sample or bad params.
Coverage coverage(std::span<const double> speed_kmh, std::span<const double> command_deg,
                  const CoverageParams& params = {});

}  // namespace ddc::control
