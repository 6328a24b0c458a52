#include "ddc/core/runtime/raw.hpp"

#include <cstring>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include "ddc/core/runtime/dispatch.hpp"
#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/node.hpp"
#include "ddc/types/registry.hpp"

namespace ddc::core {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

constexpr std::size_t kEncapsulationSize = 4;

std::uint32_t max_size_of(std::string_view type_name) {
  // A generous default for a type we only know by name; histories of raw readers and writers
  // are dynamic anyway (RawPubSubType is unbounded), so this only sizes the first allocation.
  constexpr std::uint32_t kUnknown = 64 * 1024;
  const types::TypeInfo* info = types::find_type(type_name);
  if (info == nullptr) return kUnknown;
  std::unique_ptr<fdds::TopicDataType> type(info->make_type());
  return type->m_typeSize;
}

}  // namespace

std::string check_encapsulation(std::span<const std::uint8_t> cdr) {
  if (cdr.size() <= kEncapsulationSize) {
    return "sample of " + std::to_string(cdr.size()) + " bytes: shorter than the 4-byte encapsulation header and a body";
  }
  // RTPS encapsulation identifiers: 0x0000 CDR_BE, 0x0001 CDR_LE (big-endian on the wire).
  if (cdr[0] != 0 || cdr[1] > 1) {
    char text[64];
    std::snprintf(text, sizeof text, "encapsulation 0x%02x%02x is not plain CDR (0x0000 or 0x0001)", cdr[0], cdr[1]);
    return text;
  }
  return "";
}

RawPubSubType::RawPubSubType(std::string dds_type_name, std::uint32_t max_serialized_size) {
  setName(dds_type_name.c_str());
  m_typeSize = max_serialized_size;
  m_isGetKeyDefined = false;
}

bool RawPubSubType::serialize(void* data, SerializedPayload_t* payload) {
  const auto* buffer = static_cast<const detail::RawBuffer*>(data);
  const std::uint8_t* bytes = buffer->view != nullptr ? buffer->view : buffer->bytes.data();
  const std::size_t size = buffer->view != nullptr ? buffer->view_size : buffer->bytes.size();
  if (size <= kEncapsulationSize || size > UINT32_MAX) return false;
  if (payload->max_size < size) payload->reserve(static_cast<std::uint32_t>(size));
  if (payload->max_size < size) return false;
  std::memcpy(payload->data, bytes, size);
  payload->length = static_cast<std::uint32_t>(size);
  payload->encapsulation = bytes[1] == 0 ? CDR_BE : CDR_LE;
  return true;
}

bool RawPubSubType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* buffer = static_cast<detail::RawBuffer*>(data);
  buffer->view = nullptr;
  buffer->view_size = 0;
  buffer->bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  const auto* buffer = static_cast<const detail::RawBuffer*>(data);
  const std::size_t size = buffer->view != nullptr ? buffer->view_size : buffer->bytes.size();
  return [size] { return static_cast<std::uint32_t>(size); };
}

void* RawPubSubType::createData() { return new detail::RawBuffer(); }

void RawPubSubType::deleteData(void* data) { delete static_cast<detail::RawBuffer*>(data); }

bool RawPubSubType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) { return false; }

std::string raw_dds_type_name(std::string_view type_name) {
  const types::TypeInfo* info = types::find_type(type_name);
  return std::string(info != nullptr ? info->dds_name : type_name);
}

fdds::TypeSupport raw_type_support(std::string_view type_name) {
  return fdds::TypeSupport(new RawPubSubType(raw_dds_type_name(type_name), max_size_of(type_name)));
}

bool deserialize_raw(fdds::TopicDataType& type, std::span<const std::uint8_t> cdr, void* sample) {
  if (!check_encapsulation(cdr).empty()) return false;
  SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::memcpy(payload.data, cdr.data(), cdr.size());
  payload.length = static_cast<std::uint32_t>(cdr.size());
  try {
    return type.deserialize(&payload, sample);
  } catch (...) {  // Fast CDR throws NotEnoughMemoryException on truncated input
    return false;
  }
}

// --- RawPublisher ---------------------------------------------------------------------------

RawPublisher::RawPublisher(std::shared_ptr<Context> context, const std::string& dds_topic,
                           std::string_view type_name, const QosProfile& qos)
    : type_name_(raw_dds_type_name(type_name)),
      writer_(std::move(context), dds_topic, raw_type_support(type_name), qos) {}

bool RawPublisher::publish(std::span<const std::uint8_t> cdr) {
  if (!check_encapsulation(cdr).empty()) return false;
  detail::RawBuffer buffer;
  buffer.view = cdr.data();
  buffer.view_size = cdr.size();
  return writer_.write(&buffer);
}

// --- RawSubscription ------------------------------------------------------------------------

struct RawSubscription::Core {
  /// The reader's next valid sample as a RawSample (false when none is left).
  bool take(RawSample& sample) {
    fdds::SampleInfo info;
    detail::RawBuffer buffer;
    while (reader && reader->reader().take_next_sample(&buffer, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      sample.data = std::move(buffer.bytes);
      sample.source_timestamp_ns = info.source_timestamp.to_ns();
      sample.reception_timestamp_ns = info.reception_timestamp.to_ns();
      sample.publication_guid = info.sample_identity.writer_guid();
      sample.sequence_number = info.sample_identity.sequence_number().to64long();
      return true;
    }
    return false;
  }
  std::shared_ptr<detail::SampleDispatcher<RawSample>> dispatcher;
  std::optional<detail::ReaderEntity> reader;
};

RawSubscription::RawSubscription(std::shared_ptr<Context> context, const std::string& dds_topic,
                                 std::string_view type_name, const QosProfile& qos, Callback callback,
                                 Executor* executor)
    : type_name_(raw_dds_type_name(type_name)), core_(std::make_shared<Core>()) {
  Core* core = core_.get();  // take() runs only inside the reader's notifications: core is alive
  core_->dispatcher = std::make_shared<detail::SampleDispatcher<RawSample>>(
      [core](RawSample& sample) { return core->take(sample); }, std::move(callback), executor,
      Dispatch::Executor, static_cast<std::size_t>(qos.depth));
  std::weak_ptr<Core> weak = core_;
  core_->reader.emplace(std::move(context), dds_topic, raw_type_support(type_name), qos, [weak] {
    if (auto c = weak.lock()) c->dispatcher->on_data();
  });
  core_->reader->start();
}

RawSubscription::~RawSubscription() {
  core_->reader->stop();
  core_->reader.reset();
}

int RawSubscription::matched_publishers() const { return core_->reader->matched(); }

const std::string& RawSubscription::topic_name() const { return core_->reader->topic_name(); }

std::uint64_t RawSubscription::dropped_samples() const { return core_->dispatcher->dropped(); }

std::shared_ptr<RawSubscription> create_raw_subscription(Node& node, std::string_view topic,
                                                         std::string_view type_name, const QosProfile& qos,
                                                         RawSubscription::Callback callback) {
  return std::make_shared<RawSubscription>(node.context().shared_from_this(),
                                           dds_topic_name(resolve_name(topic, node.name())), type_name, qos,
                                           std::move(callback), &node.executor());
}

std::shared_ptr<RawPublisher> create_raw_publisher(Node& node, std::string_view topic, std::string_view type_name,
                                                   const QosProfile& qos) {
  return std::make_shared<RawPublisher>(node.context().shared_from_this(),
                                        dds_topic_name(resolve_name(topic, node.name())), type_name, qos);
}

}  // namespace ddc::core
