#include "ddc/muscle_actuator_adapter/joint_muscle_table.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <utility>

namespace ddc::muscle {
namespace {

bool is_plain_name(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

/// Why a muscle-name list is unusable, or "" if it is fine.
std::string names_problem(const std::vector<std::string>& names) {
  if (names.empty()) return "needs at least one muscle name";
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (!is_plain_name(n)) return "muscle name '" + n + "' must be letters, digits, '_' or '-'";
    if (!seen.insert(n).second) return "duplicate muscle name '" + n + "'";
  }
  return "";
}

std::string number(double v) {
  std::array<char, 32> buf{};
  const auto result = std::to_chars(buf.data(), buf.data() + buf.size(), v);  // shortest round trip
  return std::string(buf.data(), result.ptr);
}

/// Why one row is unusable, or "" if it is fine. `previous_angle_deg` is NaN for the first row.
std::string row_problem(double angle_deg, std::span<const double> lengths_m, double previous_angle_deg) {
  if (!std::isfinite(angle_deg)) return "angle_deg " + number(angle_deg) + " is not finite";
  if (!std::isnan(previous_angle_deg) && !(angle_deg > previous_angle_deg)) {
    return "angle_deg " + number(angle_deg) + " is not greater than the previous row's " +
           number(previous_angle_deg) + " (angles must increase strictly)";
  }
  for (std::size_t m = 0; m < lengths_m.size(); ++m) {
    if (!std::isfinite(lengths_m[m]) || !(lengths_m[m] > 0)) {
      return "length of muscle " + std::to_string(m) + " = " + number(lengths_m[m]) + ": must be finite and > 0";
    }
  }
  return "";
}

std::string line_of(const std::string& path, const YAML::Node& node) {
  return path + ":" + std::to_string(node.Mark().line + 1);
}

double parse_number(const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) throw TableError(line_of(path, node) + ": expected a number");
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw TableError(line_of(path, node) + ": '" + node.Scalar() + "' is not a number");
  }
}

void check_size(std::size_t got, std::size_t expected, const char* what) {
  if (got != expected) {
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(expected) +
                                " values (one per muscle), got " + std::to_string(got));
  }
}

}  // namespace

JointMuscleTable::JointMuscleTable(std::vector<std::string> muscle_names, std::vector<double> angles_deg,
                                   std::vector<std::vector<double>> lengths_m)
    : muscle_names_(std::move(muscle_names)), angles_deg_(std::move(angles_deg)) {
  if (const std::string problem = names_problem(muscle_names_); !problem.empty()) throw TableError(problem);
  if (angles_deg_.size() < 2) {
    throw TableError("joint-muscle table needs at least 2 rows, got " + std::to_string(angles_deg_.size()));
  }
  if (lengths_m.size() != angles_deg_.size()) {
    throw TableError("joint-muscle table has " + std::to_string(angles_deg_.size()) + " angles but " +
                     std::to_string(lengths_m.size()) + " length rows");
  }
  lengths_m_.reserve(angles_deg_.size() * muscle_names_.size());
  double previous = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t r = 0; r < angles_deg_.size(); ++r) {
    if (lengths_m[r].size() != muscle_names_.size()) {
      throw TableError("row " + std::to_string(r) + ": " + std::to_string(lengths_m[r].size()) +
                       " lengths for " + std::to_string(muscle_names_.size()) + " muscles");
    }
    if (const std::string problem = row_problem(angles_deg_[r], lengths_m[r], previous); !problem.empty()) {
      throw TableError("row " + std::to_string(r) + ": " + problem);
    }
    previous = angles_deg_[r];
    lengths_m_.insert(lengths_m_.end(), lengths_m[r].begin(), lengths_m[r].end());
  }
}

JointMuscleTable JointMuscleTable::load(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw TableError(path + ": cannot open joint-muscle table");
  } catch (const YAML::ParserException& e) {
    throw TableError(path + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw TableError(path + ": expected a mapping with 'muscles' and 'rows'");
  std::string rows_where = path;  // "path:line" of the 'rows:' key, for errors about the whole list
  for (const auto& entry : root) {
    const std::string key = entry.first.Scalar();
    if (key != "muscles" && key != "rows") throw TableError(line_of(path, entry.first) + ": unknown key '" + key + "'");
    if (key == "rows") rows_where = line_of(path, entry.first);
  }
  const YAML::Node names_node = root["muscles"];
  const YAML::Node rows_node = root["rows"];
  if (!names_node) throw TableError(path + ": missing key 'muscles'");
  if (!rows_node) throw TableError(path + ": missing key 'rows'");
  if (!names_node.IsSequence()) throw TableError(line_of(path, names_node) + ": 'muscles' must be a list of names");

  std::vector<std::string> names;
  for (const YAML::Node& n : names_node) {
    if (!n.IsScalar()) throw TableError(line_of(path, n) + ": muscle name must be a string");
    names.push_back(n.Scalar());
  }
  if (const std::string problem = names_problem(names); !problem.empty()) {
    throw TableError(line_of(path, names_node) + ": " + problem);
  }
  if (!rows_node.IsSequence()) throw TableError(rows_where + ": 'rows' must be a list of rows");
  if (rows_node.size() < 2) {
    throw TableError(rows_where + ": needs at least 2 rows, got " + std::to_string(rows_node.size()));
  }

  std::vector<double> angles;
  std::vector<std::vector<double>> lengths;
  double previous = std::numeric_limits<double>::quiet_NaN();
  for (const YAML::Node& row : rows_node) {
    const std::string where = line_of(path, row);
    if (!row.IsSequence() || row.size() != names.size() + 1) {
      throw TableError(where + ": row must be [angle_deg, " + std::to_string(names.size()) +
                       " lengths]; got " + (row.IsSequence() ? std::to_string(row.size()) + " values" : "no list"));
    }
    const double angle = parse_number(row[0], path);
    std::vector<double> values;
    for (std::size_t m = 0; m < names.size(); ++m) values.push_back(parse_number(row[m + 1], path));
    if (const std::string problem = row_problem(angle, values, previous); !problem.empty()) {
      throw TableError(where + ": " + problem);
    }
    previous = angle;
    angles.push_back(angle);
    lengths.push_back(std::move(values));
  }
  return JointMuscleTable(std::move(names), std::move(angles), std::move(lengths));
}

void JointMuscleTable::save(const std::string& path) const {
  std::string text =
      "# Joint-to-muscle table (the muscle_actuator_adapter's body image): muscle path length [m]\n"
      "# per ankle pitch [deg] (+ = plantar flexion), linear between rows, clamped at the ends.\n"
      "# Generated from the nominal geometry of config/plant.yaml by `ddc_experiment make-table`;\n"
      "# regenerate it rather than editing by hand.\n"
      "muscles: [";
  for (std::size_t m = 0; m < muscle_names_.size(); ++m) text += (m ? ", " : "") + muscle_names_[m];
  text += "]\nrows:  # angle_deg, then one path length [m] per muscle in the order above\n";
  for (std::size_t r = 0; r < angles_deg_.size(); ++r) {
    text += "  - [" + number(angles_deg_[r]);
    for (double v : row_lengths_m(r)) text += ", " + number(v);
    text += "]\n";
  }

  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string temp = (dir / (target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) throw TableError(path + ": cannot create temporary file: " + std::strerror(errno));
  std::size_t written = 0;
  bool ok = true;
  while (ok && written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    ok = n > 0 || (n < 0 && errno == EINTR);
    if (n > 0) written += static_cast<std::size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  const int saved_errno = errno;
  ok = (::close(fd) == 0) && ok;
  if (!ok || ::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = ok ? errno : saved_errno;
    ::unlink(temp.c_str());
    throw TableError(path + ": cannot write joint-muscle table: " + std::strerror(err));
  }
}

std::span<const double> JointMuscleTable::row_lengths_m(std::size_t row) const {
  return std::span<const double>(lengths_m_).subspan(row * muscle_count(), muscle_count());
}

void JointMuscleTable::lengths_m(double angle_deg, std::span<double> out) const {
  check_size(out.size(), muscle_count(), "JointMuscleTable::lengths_m output");
  const double a = std::clamp(angle_deg, min_angle_deg(), max_angle_deg());
  // Segment [i, i+1] with angles[i] <= a; the last row maps onto the last segment's end.
  const auto upper = std::upper_bound(angles_deg_.begin(), angles_deg_.end(), a);
  const std::size_t i = std::min(static_cast<std::size_t>(upper - angles_deg_.begin()), angles_deg_.size() - 1) - 1;
  const double t = (a - angles_deg_[i]) / (angles_deg_[i + 1] - angles_deg_[i]);
  const auto lo = row_lengths_m(i);
  const auto hi = row_lengths_m(i + 1);
  for (std::size_t m = 0; m < out.size(); ++m) out[m] = lo[m] + t * (hi[m] - lo[m]);
}

double JointMuscleTable::angle_from_lengths_deg(std::span<const double> lengths_m) const {
  return closest_angle_deg(lengths_m, {});
}

double JointMuscleTable::closest_angle_deg(std::span<const double> lengths_m, std::span<const double> offset_m) const {
  check_size(lengths_m.size(), muscle_count(), "JointMuscleTable::angle_from_lengths_deg input");
  const std::size_t n = muscle_count();
  double best_distance = std::numeric_limits<double>::infinity();
  double best_angle = angles_deg_.front();
  // Project the query onto every segment of the piecewise-linear curve; keep the nearest.
  for (std::size_t i = 0; i + 1 < angles_deg_.size(); ++i) {
    const auto lo = row_lengths_m(i);
    const auto hi = row_lengths_m(i + 1);
    double dot = 0;
    double len_sq = 0;
    for (std::size_t m = 0; m < n; ++m) {
      const double q = lengths_m[m] + (offset_m.empty() ? 0.0 : offset_m[m]);
      const double d = hi[m] - lo[m];
      dot += (q - lo[m]) * d;
      len_sq += d * d;
    }
    const double t = len_sq > 0 ? std::clamp(dot / len_sq, 0.0, 1.0) : 0.0;
    double distance = 0;
    for (std::size_t m = 0; m < n; ++m) {
      const double q = lengths_m[m] + (offset_m.empty() ? 0.0 : offset_m[m]);
      const double e = q - (lo[m] + t * (hi[m] - lo[m]));
      distance += e * e;
    }
    if (distance < best_distance) {
      best_distance = distance;
      // Segment ends return the row's angle exactly (exact on table points).
      best_angle = t == 0.0   ? angles_deg_[i]
                   : t == 1.0 ? angles_deg_[i + 1]
                              : angles_deg_[i] + t * (angles_deg_[i + 1] - angles_deg_[i]);
    }
  }
  return best_angle;
}

// ---- MuscleCommandMapper ------------------------------------------------------------------

MuscleCommandMapper::MuscleCommandMapper(JointMuscleTable table, std::vector<double> pretension_m)
    : table_(std::move(table)), pretension_m_(std::move(pretension_m)) {
  check_size(pretension_m_.size(), table_.muscle_count(), "MuscleCommandMapper pretension");
  for (double p : pretension_m_) {
    if (!std::isfinite(p)) throw std::invalid_argument("MuscleCommandMapper: pretension " + number(p) + " is not finite");
  }
}

void MuscleCommandMapper::command_lengths_m(double angle_deg, std::span<double> out) const {
  table_.lengths_m(angle_deg, out);
  for (std::size_t m = 0; m < out.size(); ++m) out[m] -= pretension_m_[m];
}

double MuscleCommandMapper::angle_from_command_deg(std::span<const double> command_m) const {
  return table_.closest_angle_deg(command_m, pretension_m_);
}

}  // namespace ddc::muscle
