#include "graph.hpp"

#include <sstream>
#include <thread>

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

namespace ddcctl {

namespace rtps = eprosima::fastrtps::rtps;
namespace fdds = eprosima::fastdds::dds;

namespace {
template <class T>
std::string text_of(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

void Graph::on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) {
  const std::string prefix = text_of(info.info.m_guid.guidPrefix);
  std::lock_guard lock(mutex_);
  if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
      info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
    participants_[prefix] = info.info.m_participantName.to_string();
  } else {
    participants_.erase(prefix);
    std::erase_if(endpoints_, [&](const auto& e) { return e.first.rfind(prefix, 0) == 0; });
  }
}

void Graph::on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) {
  const std::string guid = text_of(info.info.guid());
  std::lock_guard lock(mutex_);
  if (info.status == rtps::WriterDiscoveryInfo::DISCOVERED_WRITER ||
      info.status == rtps::WriterDiscoveryInfo::CHANGED_QOS_WRITER) {
    Endpoint e;
    e.writer = true;
    e.topic = info.info.topicName().to_string();
    e.type = info.info.typeName().to_string();
    const auto p = participants_.find(text_of(info.info.guid().guidPrefix));
    if (p != participants_.end()) e.participant = p->second;
    e.reliable = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.transient_local = info.info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    endpoints_[guid] = e;
  } else {
    endpoints_.erase(guid);
  }
}

void Graph::on_subscriber_discovery(fdds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) {
  const std::string guid = text_of(info.info.guid());
  std::lock_guard lock(mutex_);
  if (info.status == rtps::ReaderDiscoveryInfo::DISCOVERED_READER ||
      info.status == rtps::ReaderDiscoveryInfo::CHANGED_QOS_READER) {
    Endpoint e;
    e.writer = false;
    e.topic = info.info.topicName().to_string();
    e.type = info.info.typeName().to_string();
    const auto p = participants_.find(text_of(info.info.guid().guidPrefix));
    if (p != participants_.end()) e.participant = p->second;
    e.reliable = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    e.transient_local = info.info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    endpoints_[guid] = e;
  } else {
    endpoints_.erase(guid);
  }
}

std::vector<Endpoint> Graph::endpoints() const {
  std::lock_guard lock(mutex_);
  std::vector<Endpoint> out;
  for (const auto& [guid, e] : endpoints_) out.push_back(e);
  return out;
}

bool Graph::wait_until(const std::function<bool(const std::vector<Endpoint>&)>& done,
                       std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (done(endpoints())) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace ddcctl
