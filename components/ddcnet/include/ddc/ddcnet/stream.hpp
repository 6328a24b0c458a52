#pragma once
/// @file The stream CSV: one row per control tick (5 Hz), the data DDC-Net is trained on.
///
/// Header, exactly:
/// `time_s,velocity_kmh,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_deg,target_kmh`
/// Row k holds the state measured at tick k, the command sent at tick k (after that measurement)
/// and the target at tick k. acceleration_mps2 and joint_velocity_dps are differences at the
/// control rate (0 on the first row).

#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ddc/ddcnet/error.hpp"

namespace ddc::ddcnet {

/// One control tick of the stream.
struct StreamRow {
  double time_s = 0;              ///< node/sim time of the tick [s]
  double velocity_kmh = 0;        ///< car speed measured at the tick [km/h]
  double acceleration_mps2 = 0;   ///< (v_k − v_{k−1}) / t_interval / 3.6 [m/s²]
  double joint_angle_deg = 0;     ///< ankle pitch measured at the tick [deg]
  double joint_velocity_dps = 0;  ///< (θ_k − θ_{k−1}) / t_interval [deg/s]
  double command_deg = 0;         ///< ankle pitch target sent at the tick (= u_{k+1}) [deg]
  double target_kmh = 0;          ///< speed target at the tick [km/h]
};

/// The header line, without the line break.
inline constexpr const char* kStreamCsvHeader =
    "time_s,velocity_kmh,acceleration_mps2,joint_angle_deg,joint_velocity_dps,command_deg,"
    "target_kmh";

/// Reads a whole stream CSV.
///
/// Rejects, with StreamError "path:line: ...": a file that cannot be opened, a header that is
/// not the one above (naming the first missing column), a row with the wrong number of fields,
/// a field that is not a number or not finite (naming the column and the text), a time_s that
/// does not increase, and fewer than `min_rows` data rows (pass horizon + 1 to demand at least
/// one training window). Blank lines are ignored; a trailing '\r' (CRLF files) is accepted.
std::vector<StreamRow> read_stream_csv(const std::string& path, std::size_t min_rows = 0);

/// Writes a stream CSV row by row. Each append is flushed to the OS at once, so a process
/// killed with SIGKILL loses at most the row being written.
class StreamCsvWriter {
 public:
  /// Creates (truncates) `path` and writes the header. Throws StreamError if it cannot.
  explicit StreamCsvWriter(const std::string& path);

  /// Appends one row with round-trip precision (read_stream_csv gives back the same doubles).
  /// Throws StreamError on a non-finite value or a write error.
  void append(const StreamRow& row);

  /// Path the writer writes to.
  const std::string& path() const { return path_; }

 private:
  struct FileCloser {
    void operator()(std::FILE* file) const;
  };
  std::string path_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::size_t line_ = 1;  // lines written so far (the header is line 1)
};

}  // namespace ddc::ddcnet
