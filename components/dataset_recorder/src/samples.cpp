#include "ddc/dataset_recorder/samples.hpp"

#include <charconv>

namespace ddc::dataset_recorder {
namespace {

std::string clean(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == ',' || c == ';' || c == '\n' || c == '\r') c = '_';
  }
  return out;
}

std::string joined(const std::vector<double>& values) {
  std::string out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out.push_back(';');
    out += format_double(values[i]);
  }
  return out;
}

std::string joined(const std::vector<std::string>& values) {
  std::string out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out.push_back(';');
    out += clean(values[i]);
  }
  return out;
}

/// Appends ",field" for each field.
class Line {
 public:
  Line(std::int64_t receive_ns, std::int64_t stamp_ns)
      : text_(std::to_string(receive_ns) + "," + std::to_string(stamp_ns)) {}
  Line& add(const std::string& field) {
    text_.push_back(',');
    text_ += field;
    return *this;
  }
  Line& add(double value) { return add(format_double(value)); }
  std::string str() const { return text_; }

 private:
  std::string text_;
};

}  // namespace

std::string format_double(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string csv_line(std::int64_t receive_ns, const VehicleStateSample& s) {
  return Line(receive_ns, s.stamp_ns)
      .add(s.speed_kmh)
      .add(s.accel_mps2)
      .add(s.accel_pedal)
      .add(s.motor_torque_nm)
      .add(std::string(s.valid ? "1" : "0"))
      .add(std::to_string(s.age_ms))
      .str();
}

std::string csv_line(std::int64_t receive_ns, const JointStateSample& s) {
  return Line(receive_ns, s.stamp_ns)
      .add(joined(s.names))
      .add(joined(s.position_deg))
      .add(joined(s.velocity_dps))
      .add(joined(s.position_from_muscles_deg))
      .str();
}

std::string csv_line(std::int64_t receive_ns, const JointCommandSample& s) {
  return Line(receive_ns, s.stamp_ns).add(joined(s.names)).add(joined(s.position_deg)).str();
}

std::string csv_line(std::int64_t receive_ns, const ControllerTargetSample& s) {
  return Line(receive_ns, s.stamp_ns).add(std::to_string(s.profile)).add(joined(s.values)).str();
}

std::string csv_line(std::int64_t receive_ns, const ControllerStatusSample& s) {
  return Line(receive_ns, s.stamp_ns)
      .add(clean(s.mode))
      .add(s.target_kmh)
      .add(s.speed_kmh)
      .add(s.command_deg)
      .add(joined(s.predicted_kmh))
      .add(s.loss)
      .add(s.solve_time_us)
      .add(s.spread_kmh)
      .add(s.residual_kmh)
      .add(s.uncertainty_kmh)
      .add(std::to_string(s.trust_gate))
      .add(s.fallback_weight)
      .str();
}

}  // namespace ddc::dataset_recorder
