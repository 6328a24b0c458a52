#include "ddc/plant_sim/coms_frame_builder.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

namespace ddc::plant_sim {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

ComsFrameBuilder::ComsFrameBuilder(can::DbcDatabase database, std::vector<can::CheckConfig> checks,
                                   ComsSignalNames names)
    : names_(std::move(names)), codec_(std::move(database), checks) {
  if (!std::isfinite(names_.accel_pedal_scale) || names_.accel_pedal_scale <= 0) {
    throw FrameBuilderConfigError("accel_pedal_scale = " + number(names_.accel_pedal_scale) +
                                  ": must be finite and > 0");
  }
  const can::DbcDatabase& db = codec_.database();
  struct Wanted {
    Source source;
    const std::string* name;
    const char* setting;
    bool required;
  };
  // Send order: pedal, torque, speed (the speed message is moved last below).
  const Wanted wanted[] = {
      {Source::kPedal, &names_.accel_pedal, "accel_pedal_signal", true},
      {Source::kPedalIdle, &names_.accel_pedal_idle, "accel_pedal_idle_signal", false},
      {Source::kTorque, &names_.motor_torque, "motor_torque_signal", true},
      {Source::kTorqueDemand, &names_.motor_torque_demand, "motor_torque_demand_signal", false},
      {Source::kSpeed, &names_.speed, "speed_signal", true},
      {Source::kSpeedStatus, &names_.speed_status, "speed_status_signal", false},
  };
  std::set<const can::Signal*> used;
  std::string speed_message;
  for (const Wanted& w : wanted) {
    if (w.name->empty()) {
      if (w.required) throw FrameBuilderConfigError(std::string(w.setting) + " = '': must name a DBC signal");
      continue;
    }
    const can::Message* carrier = nullptr;
    const can::Signal* signal = nullptr;
    for (const can::Message& m : db.messages) {
      if (const can::Signal* s = m.find_signal(*w.name)) {
        carrier = &m;
        signal = s;
        break;
      }
    }
    if (carrier == nullptr) {
      throw FrameBuilderConfigError(std::string(w.setting) + " = '" + *w.name + "': no message in " + db.source +
                                    " carries it");
    }
    if (carrier->multiplexor() != nullptr) {
      throw FrameBuilderConfigError(std::string(w.setting) + " = '" + *w.name + "': its message " + carrier->name +
                                    " is multiplexed, which plant_sim does not send");
    }
    if (!used.insert(signal).second) {
      throw FrameBuilderConfigError(std::string(w.setting) + " = '" + *w.name + "': already used by another setting");
    }
    if (w.source == Source::kSpeed) speed_message = carrier->name;
    auto it = std::find_if(outgoing_.begin(), outgoing_.end(), [&](const Outgoing& o) { return o.message == carrier->name; });
    if (it == outgoing_.end()) {
      outgoing_.push_back(Outgoing{carrier->name, {}, {}});
      it = std::prev(outgoing_.end());
    }
    it->fields.push_back(Field{signal, w.source});
  }
  std::stable_partition(outgoing_.begin(), outgoing_.end(),
                        [&](const Outgoing& o) { return o.message != speed_message; });

  // Every signal of a sent message needs a value: a reading, or the codec's counter/checksum.
  for (Outgoing& o : outgoing_) {
    std::set<std::string> generated;
    for (const can::CheckConfig& c : checks) {
      if (c.message != o.message) continue;
      if (!c.counter_signal.empty()) generated.insert(c.counter_signal);
      if (!c.checksum_signal.empty()) generated.insert(c.checksum_signal);
    }
    const can::Message* m = db.find_message(o.message);
    for (const can::Signal& s : m->signals) {
      const bool fed = std::any_of(o.fields.begin(), o.fields.end(), [&](const Field& f) { return f.signal == &s; });
      if (!fed && generated.count(s.name) == 0) {
        throw FrameBuilderConfigError("message " + o.message + " in " + db.source + ": signal " + s.name +
                                      " has no source (not a configured signal, counter or checksum)");
      }
    }
    o.inputs.resize(o.fields.size());
    for (std::size_t i = 0; i < o.fields.size(); ++i) o.inputs[i].name = o.fields[i].signal->name;
  }
  frames_.resize(outgoing_.size());
}

double ComsFrameBuilder::value_of(Source source, const ComsReading& r) const {
  switch (source) {
    case Source::kSpeed:
      return r.speed_kmh;
    case Source::kSpeedStatus:
      return r.speed_kmh > 0 ? kSpeedStatusValid : kSpeedStatusBelowMinSpeed;
    case Source::kPedal:
      return std::clamp(r.accel_pedal, 0.0, 1.0) / names_.accel_pedal_scale;
    case Source::kPedalIdle:
      return r.accel_pedal > 0 ? 0.0 : 1.0;
    case Source::kTorque:
      return r.motor_torque_nm;
    case Source::kTorqueDemand:
      return r.torque_demand_nm;
  }
  return 0;
}

const std::vector<can::CanFrame>& ComsFrameBuilder::build(const ComsReading& reading, std::chrono::nanoseconds stamp) {
  for (std::size_t k = 0; k < outgoing_.size(); ++k) {
    Outgoing& o = outgoing_[k];
    for (std::size_t i = 0; i < o.fields.size(); ++i) {
      const can::Signal& s = *o.fields[i].signal;
      double v = value_of(o.fields[i].source, reading);
      if (!std::isfinite(v)) v = 0;  // the codec refuses NaN; the plant never produces one
      if (s.has_range()) v = std::clamp(v, s.min, s.max);
      o.inputs[i].value = v;
    }
    frames_[k] = codec_.encode(o.message, std::span<const can::SignalInput>(o.inputs));
    frames_[k].timestamp = stamp;
  }
  return frames_;
}

void ComsFrameBuilder::reset() { codec_.reset_sequence(); }

std::vector<std::string> ComsFrameBuilder::message_names() const {
  std::vector<std::string> out;
  for (const Outgoing& o : outgoing_) out.push_back(o.message);
  return out;
}

}  // namespace ddc::plant_sim
