#pragma once
/// @file
/// Typed publishers and subscriptions for any ddc_types message.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "ddc/core/runtime/dispatch.hpp"
#include "ddc/core/runtime/endpoint.hpp"
#include "ddc/core/runtime/executor.hpp"
#include "ddc_types/introspection_generated.hpp"

namespace ddc::core {

/// A new TypeSupport for the generated type T.
template <class T>
eprosima::fastdds::dds::TypeSupport type_support() {
  return eprosima::fastdds::dds::TypeSupport(new typename types::PubSubTypeOf<T>::type());
}

/// Publishes T on one DDS topic. A lifecycle publisher (made by Node::create_publisher) sends
/// only while its node is active; publish() then returns false and drops the sample.
template <class T>
class Publisher {
 public:
  /// @param gate when set, samples are sent only while *gate is true.
  Publisher(std::shared_ptr<Context> context, const std::string& dds_topic, const QosProfile& qos,
            std::shared_ptr<const std::atomic<bool>> gate = nullptr)
      : writer_(std::move(context), dds_topic, type_support<T>(), qos), gate_(std::move(gate)) {}

  /// True when the sample was handed to DDS; false when the node is inactive or DDS refused it.
  bool publish(const T& message) {
    if (gate_ && !gate_->load(std::memory_order_acquire)) return false;
    return writer_.write(&message);
  }
  /// True while the publisher would send (always for non-lifecycle publishers).
  bool is_activated() const { return !gate_ || gate_->load(std::memory_order_acquire); }
  /// Number of matched subscriptions (in any process).
  int matched_subscriptions() const { return writer_.matched(); }
  /// True when the reader with GUID @p reader is matched (for replies to a known client).
  bool matched_with(const Guid& reader) const { return writer_.matched_with(reader); }
  const std::string& topic_name() const { return writer_.topic_name(); }

 private:
  detail::WriterEntity writer_;
  std::shared_ptr<const std::atomic<bool>> gate_;
};

/// Calls a callback for every valid sample of T on one DDS topic: through @p executor when one
/// is given (node subscriptions, see Dispatch and detail::SampleDispatcher), else on the DDS
/// listener thread. Invalid samples (ones that fail to deserialize) and instance-state
/// notifications are skipped. Callbacks never run concurrently with each other.
template <class T>
class Subscription {
 public:
  using Callback = std::function<void(const T&)>;

  Subscription(std::shared_ptr<Context> context, const std::string& dds_topic, const QosProfile& qos,
               Callback callback, Executor* executor = nullptr, Dispatch dispatch = Dispatch::Executor)
      : core_(std::make_shared<Core>()) {
    Core* core = core_.get();  // take() runs only inside the reader's notifications: core is alive
    core_->dispatcher = std::make_shared<detail::SampleDispatcher<T>>(
        [core](T& sample) {
          eprosima::fastdds::dds::SampleInfo info;
          while (core->reader && core->reader->reader().take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) return true;
          }
          return false;
        },
        std::move(callback), executor, dispatch, static_cast<std::size_t>(qos.depth));
    std::weak_ptr<Core> weak = core_;
    core_->reader.emplace(std::move(context), dds_topic, type_support<T>(), qos, [weak] {
      if (auto c = weak.lock()) c->dispatcher->on_data();
    });
    core_->reader->start();
  }
  ~Subscription() {
    // No DDS callback reaches the callback after stop(); then the reader goes.
    core_->reader->stop();
    core_->reader.reset();
  }
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  /// Number of matched publishers (in any process).
  int matched_publishers() const { return core_->reader->matched(); }
  const std::string& topic_name() const { return core_->reader->topic_name(); }
  /// Samples dropped because the node's executor fell more than the QoS depth behind.
  std::uint64_t dropped_samples() const { return core_->dispatcher->dropped(); }

 private:
  struct Core {
    std::shared_ptr<detail::SampleDispatcher<T>> dispatcher;
    std::optional<detail::ReaderEntity> reader;
  };
  std::shared_ptr<Core> core_;
};

}  // namespace ddc::core
