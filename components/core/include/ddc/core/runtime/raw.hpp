#pragma once
/// @file
/// Raw CDR publishers and subscriptions: the serialized bytes of a topic's samples exactly as
/// they travel on DDS (the 4-byte RTPS encapsulation header, then the CDR body), without
/// deserializing them. What recorders (MCAP's `cdr` message encoding), players and bridges need.
///
/// The endpoints use RawPubSubType, a TopicDataType registered under the original type's DDS
/// name, so they match the typed endpoints of that type in every other participant (matching is
/// by topic and type name; our types carry no TypeObject). One participant can register a type
/// name only once, though: a raw and a typed endpoint of the same type cannot share a Context
/// (Context::topic throws DdsError naming the type); give the raw ones a Context of their own, or
/// deserialize the raw bytes with the typed PubSubType (deserialize_raw).

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include "ddc/core/runtime/endpoint.hpp"
#include "ddc/core/runtime/executor.hpp"

namespace ddc::core {

class Node;

/// One sample as it came off DDS.
struct RawSample {
  /// Encapsulation header (e.g. 00 01 00 00: plain CDR, little endian) followed by the CDR body.
  std::vector<std::uint8_t> data;
  /// The writer's wall clock when it wrote the sample [ns since the Unix epoch].
  std::int64_t source_timestamp_ns = 0;
  /// This reader's wall clock when the sample arrived [ns since the Unix epoch].
  std::int64_t reception_timestamp_ns = 0;
  /// The writer that sent it, and its sequence number (increases by one per sample it wrote).
  Guid publication_guid;
  std::uint64_t sequence_number = 0;
};

/// Checks that @p cdr starts with a plain CDR encapsulation header (CDR_BE or CDR_LE, options
/// 0) and has a body. @returns an empty string when it does, else what is wrong.
std::string check_encapsulation(std::span<const std::uint8_t> cdr);

/// A TopicDataType whose samples are serialized bytes (detail::RawBuffer), registered under the
/// DDS name of the type they are. Use through RawPublisher and RawSubscription.
class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// @param dds_type_name e.g. "ddc_msgs::msg::dds_::VehicleState_"
  /// @param max_serialized_size the real type's m_typeSize (a hint for history allocation).
  RawPubSubType(std::string dds_type_name, std::uint32_t max_serialized_size);

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override;
};

/// A TypeSupport of RawPubSubType for the registered type named @p type_name (its DDS, ROS or
/// IDL name, see ddc::types::find_type). A name not in the registry is used verbatim as the
/// DDS type name (a type we only know from discovery).
eprosima::fastdds::dds::TypeSupport raw_type_support(std::string_view type_name);

/// The DDS name for @p type_name as raw_type_support() registers it.
std::string raw_dds_type_name(std::string_view type_name);

/// Deserializes @p cdr into @p sample, a sample created by @p type (a typed PubSubType, e.g.
/// from ddc::types::TypeInfo::make_type). @returns false when the bytes do not decode.
bool deserialize_raw(eprosima::fastdds::dds::TopicDataType& type, std::span<const std::uint8_t> cdr,
                     void* sample);

/// Writes serialized samples of one type on one DDS topic. Not gated by a lifecycle state.
class RawPublisher {
 public:
  /// @throws DdsError when the writer cannot be created (e.g. the Context already has a typed
  /// endpoint of the type).
  RawPublisher(std::shared_ptr<Context> context, const std::string& dds_topic, std::string_view type_name,
               const QosProfile& qos);

  /// Sends @p cdr (encapsulation header included) as one sample. False when the bytes have no
  /// valid encapsulation header (check_encapsulation) or DDS refused them; nothing is sent then.
  bool publish(std::span<const std::uint8_t> cdr);
  int matched_subscriptions() const { return writer_.matched(); }
  const std::string& topic_name() const { return writer_.topic_name(); }
  const std::string& type_name() const { return type_name_; }

 private:
  std::string type_name_;
  detail::WriterEntity writer_;
};

/// Calls a callback with every sample of one DDS topic, serialized, as RawSample: through
/// @p executor when one is given (serialised with its other callbacks), else on the DDS listener
/// thread (callbacks never run concurrently). The same locking rules as Subscription apply.
class RawSubscription {
 public:
  using Callback = std::function<void(const RawSample&)>;

  /// @throws DdsError when the reader cannot be created.
  RawSubscription(std::shared_ptr<Context> context, const std::string& dds_topic, std::string_view type_name,
                  const QosProfile& qos, Callback callback, Executor* executor = nullptr);
  ~RawSubscription();
  RawSubscription(const RawSubscription&) = delete;
  RawSubscription& operator=(const RawSubscription&) = delete;

  int matched_publishers() const;
  const std::string& topic_name() const;
  const std::string& type_name() const { return type_name_; }
  /// Samples dropped because the executor fell more than the QoS depth behind.
  std::uint64_t dropped_samples() const;

 private:
  struct Core;
  std::string type_name_;
  std::shared_ptr<Core> core_;
};

/// A raw subscription of @p node to @p topic (resolved like Node::create_subscription), whose
/// callback runs on the node's executor, serialised with the node's other callbacks.
std::shared_ptr<RawSubscription> create_raw_subscription(Node& node, std::string_view topic,
                                                         std::string_view type_name, const QosProfile& qos,
                                                         RawSubscription::Callback callback);
/// A raw publisher in @p node's Context on @p topic (resolved like Node::create_publisher); it
/// sends in every lifecycle state.
std::shared_ptr<RawPublisher> create_raw_publisher(Node& node, std::string_view topic, std::string_view type_name,
                                                   const QosProfile& qos);

namespace detail {
/// The sample object of RawPubSubType: a view to send without a copy, or received bytes.
struct RawBuffer {
  const std::uint8_t* view = nullptr;  ///< when set, serialize() sends [view, view + view_size)
  std::size_t view_size = 0;
  std::vector<std::uint8_t> bytes;     ///< otherwise sends these; deserialize() fills them
};
}  // namespace detail

}  // namespace ddc::core
