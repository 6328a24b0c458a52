#pragma once
/// @file
/// The joint-to-muscle table — the robot's "body image": muscle path length [m] for each ankle
/// pitch [deg] (+ = plantar flexion), piecewise linear between rows. Built from the nominal
/// geometry by `ddc_experiment make-table` and shipped as config/joint_muscle_table.yaml.
///
/// File format (YAML):
///   muscles: [tibialis_anterior, soleus, gastrocnemius]
///   rows:                      # angle_deg, then one path length [m] per muscle
///     - [-20.0, 0.38, 0.37, 0.57]
///     - ...
/// Angles strictly increasing, at least 2 rows, every value finite, lengths > 0.

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace ddc::muscle {

/// Bad table content; the message names "path:line" when loaded from a file.
class TableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class JointMuscleTable {
 public:
  /// Loads and validates a table file. @throws TableError "path:line: reason".
  static JointMuscleTable load(const std::string& path);

  /// @param lengths_m [row][muscle]; validates like load(). @throws TableError
  JointMuscleTable(std::vector<std::string> muscle_names, std::vector<double> angles_deg,
                   std::vector<std::vector<double>> lengths_m);

  /// Writes the table atomically (temp file in the same directory, fsync, rename), with a header
  /// comment saying it is generated. Values round-trip exactly. @throws TableError on I/O failure.
  void save(const std::string& path) const;

  std::span<const std::string> muscle_names() const { return muscle_names_; }
  std::size_t muscle_count() const { return muscle_names_.size(); }
  std::span<const double> angles_deg() const { return angles_deg_; }
  double min_angle_deg() const { return angles_deg_.front(); }
  double max_angle_deg() const { return angles_deg_.back(); }
  /// Lengths of row `row` [m], one per muscle.
  std::span<const double> row_lengths_m(std::size_t row) const;

  /// Path lengths [m] at `angle_deg`, linearly interpolated, clamped to the table's range.
  /// @param out muscle_count() values. @throws std::invalid_argument on a size mismatch.
  void lengths_m(double angle_deg, std::span<double> out) const;

  /// Inverse: the angle [deg] on the table's piecewise-linear curve closest (least squares over
  /// all muscles) to `lengths_m`; exact at table rows. @throws std::invalid_argument on size.
  double angle_from_lengths_deg(std::span<const double> lengths_m) const;

 private:
  friend class MuscleCommandMapper;
  /// Least-squares angle for lengths_m + offset_m (offset may be empty = zeros); no allocation.
  double closest_angle_deg(std::span<const double> lengths_m, std::span<const double> offset_m) const;

  std::vector<std::string> muscle_names_;
  std::vector<double> angles_deg_;
  std::vector<double> lengths_m_;  // row-major: rows × muscles
};

/// The adapter's command law: winch length = table(clamp(θ)) − pretension, per muscle.
class MuscleCommandMapper {
 public:
  /// @param pretension_m one value per table muscle [m] (> 0 winds the wire short of the path).
  /// @throws std::invalid_argument on a size mismatch or a non-finite value.
  MuscleCommandMapper(JointMuscleTable table, std::vector<double> pretension_m);

  /// Commanded winch lengths [m] for ankle target `angle_deg` (clamped to the table range).
  void command_lengths_m(double angle_deg, std::span<double> out) const;
  /// Joint angle [deg] the table assigns to winch lengths `command_m` (pretension added back).
  /// @throws std::invalid_argument on a size mismatch.
  double angle_from_command_deg(std::span<const double> command_m) const;

  const JointMuscleTable& table() const { return table_; }
  std::span<const double> pretension_m() const { return pretension_m_; }

 private:
  JointMuscleTable table_;
  std::vector<double> pretension_m_;
};

}  // namespace ddc::muscle
