#pragma once
/// @file
/// What a participant has discovered on its domain: participants, and every other participant's
/// writers and readers (DDS topic, type, QoS). Filled by Fast DDS discovery callbacks (notes §6:
/// 2.9 has no builtin-topic readers).

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

namespace ddcctl {

struct Endpoint {
  bool writer = false;
  std::string topic;  ///< DDS topic name ("rt/counter")
  std::string type;   ///< DDS type name ("ddc_msgs::msg::dds_::Counter_")
  std::string participant;  ///< participant name ("" if not yet known)
  bool reliable = true;
  bool transient_local = false;
};

class Graph : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

  /// A copy of the endpoints known now.
  std::vector<Endpoint> endpoints() const;
  /// Waits until @p done(endpoints) is true or @p timeout passes; returns the last result.
  bool wait_until(const std::function<bool(const std::vector<Endpoint>&)>& done,
                  std::chrono::nanoseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, Endpoint> endpoints_;        // by GUID text
  std::map<std::string, std::string> participants_;  // GUID prefix text → name
};

}  // namespace ddcctl
