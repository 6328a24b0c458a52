#include "ddc/core/runtime/context.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <typeinfo>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

namespace ddc::core {

namespace fdds = eprosima::fastdds::dds;

namespace {

/// Appends one line per participant discovery and authentication event to the file named by
/// $DDC_DDS_DISCOVERY_LOG (a diagnostic for secure bringups: which pair of participants never
/// authenticated, and whether one lost the other first). Every process of a launch may append to
/// the same file: one write(2) per line, O_APPEND. It also raises Fast DDS's log verbosity to
/// warnings (printed on stderr, with its errors), which its default hides.
class DiscoveryTrace {
 public:
  explicit DiscoveryTrace(std::string participant) : participant_(std::move(participant)) {
    const char* path = std::getenv("DDC_DDS_DISCOVERY_LOG");
    if (path != nullptr && *path != '\0') {
      fd_ = ::open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
      // Fast DDS's own warnings too (its default shows only errors), on stderr: a tool's stdout
      // (ddcctl's listing) stays its output.
      namespace log = eprosima::fastdds::dds;
      log::Log::ClearConsumers();
      log::Log::RegisterConsumer(std::make_unique<log::StdoutErrConsumer>());
      log::Log::SetVerbosity(log::Log::Warning);
    }
  }
  ~DiscoveryTrace() {
    if (fd_ >= 0) ::close(fd_);
  }
  DiscoveryTrace(const DiscoveryTrace&) = delete;
  DiscoveryTrace& operator=(const DiscoveryTrace&) = delete;

  bool on() const { return fd_ >= 0; }

  /// "<unix time s> pid <pid> <participant> <local guid prefix>: <event> <remote guid> <remote name>"
  void write(const fdds::DomainParticipant* local, const std::string& event, const eprosima::fastrtps::rtps::GUID_t& remote,
             const std::string& remote_name) const {
    if (fd_ < 0) return;
    std::ostringstream line;
    const auto now = std::chrono::system_clock::now().time_since_epoch();
    line << std::fixed << std::setprecision(3) << std::chrono::duration<double>(now).count() << " pid " << ::getpid()
         << " " << participant_ << " " << (local != nullptr ? local->guid().guidPrefix : eprosima::fastrtps::rtps::GuidPrefix_t())
         << ": " << event << " " << remote << " " << remote_name << "\n";
    const std::string text = line.str();
    (void)!::write(fd_, text.data(), text.size());
  }

 private:
  std::string participant_;
  int fd_ = -1;
};

const char* discovery_event(eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS status) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  switch (status) {
    case Info::DISCOVERED_PARTICIPANT: return "discovered";
    case Info::CHANGED_QOS_PARTICIPANT: return "changed";
    case Info::REMOVED_PARTICIPANT: return "removed";
    case Info::DROPPED_PARTICIPANT: return "dropped (lease expired)";
  }
  return "?";
}

/// Forwards discovery callbacks to a tool's listener (and to the DiscoveryTrace when it is on).
/// Installed with a mask without data_on_readers: the participant listener's on_data_on_readers
/// would otherwise swallow every reader's on_data_available (Fast DDS 2.9).
class ForwardingListener : public fdds::DomainParticipantListener {
 public:
  ForwardingListener(fdds::DomainParticipantListener* target, const std::string& name) : target_(target), trace_(name) {}
  void on_participant_discovery(fdds::DomainParticipant* p,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (trace_.on()) trace_.write(p, discovery_event(info.status), info.info.m_guid, info.info.m_participantName.to_string());
    if (target_ != nullptr) target_->on_participant_discovery(p, std::move(info));
  }
  void onParticipantAuthentication(fdds::DomainParticipant* p,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
    trace_.write(p, info.status == Info::AUTHORIZED_PARTICIPANT ? "authorized" : "unauthorized", info.guid, "");
  }
  void on_subscriber_discovery(fdds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (target_ != nullptr) target_->on_subscriber_discovery(p, std::move(info));
  }
  void on_publisher_discovery(fdds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (target_ != nullptr) target_->on_publisher_discovery(p, std::move(info));
  }

 private:
  fdds::DomainParticipantListener* target_;
  DiscoveryTrace trace_;
};

eprosima::fastrtps::Duration_t to_duration(std::chrono::nanoseconds ns) {
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(ns);
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(s.count()), static_cast<uint32_t>((ns - s).count()));
}

template <class Qos>
void apply_profile(Qos& q, const QosProfile& profile, const fdds::TypeSupport& type, bool data_sharing) {
  q.reliability().kind = profile.reliability == Reliability::Reliable
                             ? fdds::RELIABLE_RELIABILITY_QOS
                             : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = profile.durability == Durability::TransientLocal
                            ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = profile.depth;
  if (!data_sharing) q.data_sharing().off();
  q.endpoint().history_memory_policy = history_memory_policy(type);
}

bool environment_flag(const char* name) {
  const char* text = std::getenv(name);
  if (text == nullptr) return false;
  const std::string value(text);
  return value == "1" || value == "true" || value == "TRUE" || value == "True";
}

/// Makes @p discovery a SUPER_CLIENT of the servers in $ROS_DISCOVERY_SERVER. Fast DDS turns a
/// SIMPLE participant into a plain CLIENT from that variable by itself (at creation, whatever the
/// transports); it only skips that when the protocol is already something else, as here.
void become_super_client(eprosima::fastrtps::rtps::DiscoverySettings& discovery) {
  const char* servers = std::getenv(eprosima::fastdds::rtps::DEFAULT_ROS2_MASTER_URI);
  if (servers == nullptr || *servers == '\0' ||
      discovery.discoveryProtocol != eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE) {
    return;
  }
  eprosima::fastdds::rtps::RemoteServerList_t list;
  if (!eprosima::fastdds::rtps::load_environment_server_info(servers, list)) {
    throw DdsError(std::string(eprosima::fastdds::rtps::DEFAULT_ROS2_MASTER_URI) + " = '" + servers +
                   "': expected host:port[;host:port...] (a host that resolves)");
  }
  discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::SUPER_CLIENT;
  discovery.m_DiscoveryServers = std::move(list);
}

}  // namespace

int domain_id_from_environment() {
  const char* text = std::getenv("ROS_DOMAIN_ID");
  if (text == nullptr || *text == '\0') return 0;
  char* end = nullptr;
  const long id = std::strtol(text, &end, 10);
  if (*end != '\0' || id < 0 || id > 232) {
    throw DdsError(std::string("ROS_DOMAIN_ID = '") + text + "': must be an integer in [0, 232]");
  }
  return static_cast<int>(id);
}

eprosima::fastrtps::rtps::MemoryManagementPolicy_t history_memory_policy(const fdds::TypeSupport& type) {
  if (type.is_bounded() && type->m_typeSize <= kPreallocatedHistoryMaxBytes) {
    return eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  }
  return eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
}

namespace {
/// Fast DDS 2.9.1's intra-process delivery of its builtin (discovery) traffic between two
/// participants of one process can follow a reader proxy left dangling when one of them is
/// deleted (a crash in intraprocess_gap; eProsima/Fast-DDS#5034, fixed in later releases), which
/// a recorder's second participant or a test's several ones hit about once in a hundred
/// tear-downs. Discovery between participants of one process therefore goes through the
/// transport; user data keeps the direct intra-process path. A profiles file that turned
/// intra-process delivery off entirely is left alone. Process-wide, set before any participant.
void limit_intraprocess_delivery_to_user_data() {
  static std::once_flag once;
  std::call_once(once, [] {
    using eprosima::fastrtps::IntraprocessDeliveryType;
    using eprosima::fastrtps::xmlparser::XMLProfileManager;
    eprosima::fastrtps::LibrarySettingsAttributes settings = XMLProfileManager::library_settings();
    if (settings.intraprocess_delivery != IntraprocessDeliveryType::INTRAPROCESS_FULL) return;
    settings.intraprocess_delivery = IntraprocessDeliveryType::INTRAPROCESS_USER_DATA_ONLY;
    XMLProfileManager::library_settings(settings);
  });
}
}  // namespace

std::shared_ptr<Context> Context::create(ContextOptions options) {
  return std::shared_ptr<Context>(new Context(std::move(options)));
}

Context::Context(ContextOptions options) : options_(std::move(options)) {
  domain_id_ = options_.domain_id ? *options_.domain_id : domain_id_from_environment();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Applies FASTRTPS_DEFAULT_PROFILES_FILE (e.g. config/dds/udp_loopback.xml) to the defaults.
  factory->load_profiles();
  limit_intraprocess_delivery_to_user_data();
  fdds::DomainParticipantQos pqos = factory->get_default_participant_qos();
  pqos.name(options_.name);
  auto& discovery = pqos.wire_protocol().builtin.discovery_config;
  discovery.leaseDuration_announcementperiod = to_duration(options_.announcement_period);
  discovery.leaseDuration = to_duration(options_.lease_duration);
  if (options_.super_client || environment_flag("ROS_SUPER_CLIENT")) become_super_client(discovery);
  switch (options_.transport) {
    case Transport::Default:
      break;
    case Transport::UdpLoopback: {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList.emplace_back("127.0.0.1");
      pqos.transport().user_transports = {udp};
      pqos.transport().use_builtin_transports = false;
      break;
    }
    case Transport::Shm:
      pqos.transport().user_transports = {
          std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>()};
      pqos.transport().use_builtin_transports = false;
      break;
  }
  enclave_ = options_.security;
  if (!enclave_ && options_.security_from_environment) enclave_ = security::enclave_from_environment(options_.name);
  if (enclave_) {
    // Fast DDS's plugins refuse a bad file without saying which or why: check them first.
    try {
      security_status_ = security::check_enclave(*enclave_);
    } catch (const security::SecurityError& e) {
      throw security::SecurityError("DDS-Security, enclave '" + enclave_->name + "': " + e.what());
    }
    for (auto& [name, value] : security::participant_properties(*enclave_)) {
      pqos.properties().properties().emplace_back(name, value);
    }
  }
  listener_ = std::make_unique<ForwardingListener>(options_.discovery_listener, options_.name);
  participant_ = factory->create_participant(
      static_cast<fdds::DomainId_t>(domain_id_), pqos, listener_.get(),
      fdds::StatusMask::all() >> fdds::StatusMask::data_on_readers());
  if (participant_ == nullptr) {
    throw DdsError("cannot create a DomainParticipant on domain " + std::to_string(domain_id_) +
                   (enclave_ ? " with DDS-Security (enclave '" + enclave_->name +
                                   "'; its files passed the checks: does the governance or the grant in " +
                                   enclave_->permissions.string() + " cover this domain?)"
                             : std::string(" (check FASTRTPS_DEFAULT_PROFILES_FILE and the transport)")));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create the DDS publisher/subscriber");
  }
}

Context::~Context() {
  // Nodes (and with them every writer, reader and topic) are gone: they hold the Context.
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

std::shared_ptr<fdds::Topic> Context::topic(const std::string& dds_name, fdds::TypeSupport type) {
  std::lock_guard lock(mutex_);
  const std::string type_name = type.get_type_name();
  if (auto it = topics_.find(dds_name); it != topics_.end()) {
    if (auto existing = it->second.lock()) {
      if (existing->get_type_name() != type_name) {
        throw DdsError("topic " + dds_name + " is used with type " + existing->get_type_name() +
                       " in this process; cannot use it with " + type_name);
      }
      return existing;
    }
  }
  if (auto known = types_.find(type_name); known != types_.end()) {
    // One TopicDataType per type name in a participant: a raw endpoint (RawPubSubType) would
    // otherwise get the typed serializer, or a typed one the raw bytes.
    const fdds::TopicDataType& registered = *known->second.get();
    const fdds::TopicDataType& wanted = *type.get();
    if (typeid(registered) != typeid(wanted)) {
      throw DdsError("type " + type_name + " is registered in this participant by another TopicDataType (" +
                     typeid(registered).name() + "); raw and typed endpoints of one type need separate Contexts");
    }
  } else {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register type " + type_name);
    }
    types_.emplace(type_name, type);
  }
  fdds::Topic* raw = participant_->create_topic(dds_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (raw == nullptr) throw DdsError("cannot create topic " + dds_name + " of type " + type_name + access_hint(dds_name));
  std::shared_ptr<fdds::Topic> shared(raw, [this](fdds::Topic* t) {
    std::lock_guard deleter_lock(mutex_);
    participant_->delete_topic(t);
  });
  topics_[dds_name] = shared;
  return shared;
}

std::string Context::access_hint(const std::string& dds_topic) const {
  if (!enclave_) return "";
  return " (DDS-Security: " + enclave_->permissions.string() + " does not grant enclave '" + enclave_->name +
         "' this access to " + dds_topic + "?)";
}

fdds::DataWriterQos Context::writer_qos(const QosProfile& profile, const fdds::TypeSupport& type) const {
  fdds::DataWriterQos q = publisher_->get_default_datawriter_qos();
  apply_profile(q, profile, type, options_.data_sharing);
  return q;
}

fdds::DataReaderQos Context::reader_qos(const QosProfile& profile, const fdds::TypeSupport& type) const {
  fdds::DataReaderQos q = subscriber_->get_default_datareader_qos();
  apply_profile(q, profile, type, options_.data_sharing);
  return q;
}

}  // namespace ddc::core
