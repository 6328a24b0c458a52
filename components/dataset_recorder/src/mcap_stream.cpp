#include "ddc/dataset_recorder/mcap_stream.hpp"

#include <cstring>
#include <map>
#include <set>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "ddc/dataset_recorder/files.hpp"
#include "ddc/dataset_recorder/messages.hpp"
#include "ddc/dataset_recorder/recorder.hpp"
#include "ddc/dataset_recorder/stream_row_builder.hpp"
#include "ddc/mcap/reader.hpp"

namespace ddc::dataset_recorder {
namespace {

template <class Msg>
Msg decode(const std::string& where, const mcap::Message& m) {
  typename types::PubSubTypeOf<Msg>::type type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(m.data.size()));
  std::memcpy(payload.data, m.data.data(), m.data.size());
  payload.length = static_cast<std::uint32_t>(m.data.size());
  Msg out;
  bool ok = false;
  try {
    ok = m.data.size() > 4 && type.deserialize(&payload, &out);
  } catch (...) {
    ok = false;
  }
  if (!ok) throw RecorderError(where + ": message " + std::to_string(m.sequence) + " does not decode");
  return out;
}

/// controller/status from a session recorded before issue 12 appended its five fields: such a
/// sample is the older prefix of today's, so it decodes with them zero (gate off, no spread).
ddc_msgs::msg::ControllerStatus decode_status(const std::string& where, const mcap::Message& m) {
  try {
    return decode<ddc_msgs::msg::ControllerStatus>(where, m);
  } catch (const RecorderError&) {
    // spread, residual, uncertainty (3 f64), trust_gate (u8), 7 bytes of alignment, fallback_weight (f64)
    constexpr std::size_t kAppendedBytes = 3 * 8 + 1 + 7 + 8;
    mcap::Message older = m;
    older.data.resize(m.data.size() + kAppendedBytes, 0);
    return decode<ddc_msgs::msg::ControllerStatus>(where, older);
  }
}

double number(const mcap::Metadata& meta, const std::string& key, const std::string& path) {
  const auto it = meta.metadata.find(key);
  if (it == meta.metadata.end()) throw RecorderError(path + ": ddc_session metadata has no '" + key + "'");
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    throw RecorderError(path + ": ddc_session metadata '" + key + "' = '" + it->second + "' is not a number");
  }
}

}  // namespace

McapStream stream_from_mcap(const std::string& path) {
  try {
    mcap::Reader reader(path);
    const mcap::Metadata* session = nullptr;
    for (const mcap::Metadata& m : reader.summary().metadata) {
      if (m.name == kMcapSessionMetadata) session = &m;
    }
    if (session == nullptr) throw RecorderError(path + ": no ddc_session metadata (not a dataset_recorder session)");
    StreamBuilderOptions options;
    options.control_period_s = number(*session, "control_period_s", path);
    options.max_state_age_s = number(*session, "max_state_age_s", path);
    options.gap_periods = number(*session, "gap_periods", path);
    std::int64_t origin = 0;
    try {
      origin = std::stoll(session->metadata.at("start_time_ns"));
    } catch (const std::exception&) {
      throw RecorderError(path + ": ddc_session metadata has no integer 'start_time_ns'");
    }
    StreamRowBuilder builder(options);
    McapStream out;
    const std::set<std::string> topics = {"vehicle/state", "musashi/joint_state", "musashi/joint_command",
                                          "controller/target", "controller/status"};
    reader.read_messages(
        [&](const mcap::Channel& c, const mcap::Message& m) {
          const std::string where = path + ": " + c.topic;
          ++out.messages;
          if (c.topic == "vehicle/state") {
            builder.on_vehicle_state(from_msg(decode<ddc_msgs::msg::VehicleState>(where, m)));
          } else if (c.topic == "musashi/joint_state") {
            builder.on_joint_state(from_msg(decode<ddc_msgs::msg::JointState>(where, m)));
          } else if (c.topic == "controller/target") {
            builder.on_target(from_msg(decode<ddc_msgs::msg::ControllerTarget>(where, m)));
          } else if (c.topic == "controller/status") {
            builder.on_status(from_msg(decode_status(where, m)));
          } else if (c.topic == "musashi/joint_command") {
            const auto row = builder.on_command(from_msg(decode<ddc_msgs::msg::JointCommand>(where, m)), origin);
            if (row) {
              out.rows.push_back(*row);
            } else {
              ++out.skipped;
            }
          }
        },
        &topics);
    return out;
  } catch (const mcap::McapError& e) {
    throw RecorderError(e.what());
  }
}

}  // namespace ddc::dataset_recorder
