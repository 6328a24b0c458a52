// Raw CDR endpoints: a raw subscription hands over the bytes a typed publisher put on DDS
// (encapsulation header included) with their timestamps, a raw publisher's bytes reach a typed
// subscription as the message they encode, and raw and typed endpoints of one type are refused
// in one participant.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"
#include "ddc/core/runtime/raw.hpp"
#include "ddc/types/registry.hpp"
#include "process.hpp"

namespace {

using namespace std::chrono_literals;
namespace core = ddc::core;
using ddc_msgs::msg::VehicleState;

template <class Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = 15s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

VehicleState state(double speed, std::uint32_t age) {
  VehicleState m;
  m.stamp().sec(12);
  m.stamp().nanosec(345);
  m.speed_kmh(speed);
  m.accel_mps2(-0.5);
  m.accel_pedal(0.25);
  m.motor_torque_nm(80.0);
  m.valid(true);
  m.age_ms(age);
  return m;
}

/// What the generated PubSubType makes of @p m: the bytes a typed writer sends.
std::vector<std::uint8_t> serialized(const VehicleState& m) {
  ddc_msgs::msg::VehicleStatePubSubType type;
  VehicleState copy = m;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &payload));
  return {payload.data, payload.data + payload.length};
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class RawCollector {
 public:
  void add(const core::RawSample& s) {
    std::lock_guard lock(mutex_);
    samples_.push_back(s);
  }
  std::vector<core::RawSample> samples() {
    std::lock_guard lock(mutex_);
    return samples_;
  }

 private:
  std::mutex mutex_;
  std::vector<core::RawSample> samples_;
};

TEST(RawPubSub, RawSubscriptionGetsTheTypedWritersBytesAndTimestamps) {
  ddc::test::use_loopback_domain(1);
  auto typed_context = core::Context::create();
  auto raw_context = core::Context::create();
  const std::string topic = core::dds_topic_name("vehicle/state");
  core::Publisher<VehicleState> publisher(typed_context, topic, core::qos::kCommand);
  RawCollector collector;
  core::RawSubscription raw(raw_context, topic, "ddc_msgs/msg/VehicleState", core::qos::kCommand,
                            [&](const core::RawSample& s) { collector.add(s); });
  EXPECT_EQ(raw.type_name(), "ddc_msgs::msg::dds_::VehicleState_");
  ASSERT_TRUE(eventually([&] { return raw.matched_publishers() == 1 && publisher.matched_subscriptions() == 1; }));

  const std::int64_t before = wall_ns();
  for (std::uint32_t i = 0; i < 20; ++i) ASSERT_TRUE(publisher.publish(state(10.0 + i, i)));
  ASSERT_TRUE(eventually([&] { return collector.samples().size() == 20; }));
  const std::int64_t after = wall_ns();

  const auto samples = collector.samples();
  ddc_msgs::msg::VehicleStatePubSubType type;
  for (std::uint32_t i = 0; i < 20; ++i) {
    const core::RawSample& s = samples[i];
    EXPECT_EQ(s.data, serialized(state(10.0 + i, i))) << "sample " << i;
    EXPECT_EQ(core::check_encapsulation(s.data), "");
    VehicleState decoded;
    ASSERT_TRUE(core::deserialize_raw(type, s.data, &decoded));
    EXPECT_DOUBLE_EQ(decoded.speed_kmh(), 10.0 + i);
    EXPECT_EQ(decoded.age_ms(), i);
    // Both clocks are this host's wall clock: inside the publishing window.
    EXPECT_GE(s.source_timestamp_ns, before);
    EXPECT_LE(s.source_timestamp_ns, s.reception_timestamp_ns);
    EXPECT_LE(s.reception_timestamp_ns, after);
    EXPECT_EQ(s.sequence_number, i + 1);
    EXPECT_EQ(s.publication_guid, samples[0].publication_guid);
  }
}

TEST(RawPubSub, RawPublisherBytesReachATypedSubscription) {
  ddc::test::use_loopback_domain(2);
  auto typed_context = core::Context::create();
  auto raw_context = core::Context::create();
  const std::string topic = core::dds_topic_name("vehicle/state");
  std::mutex mutex;
  std::vector<VehicleState> received;
  auto subscription = std::make_unique<core::Subscription<VehicleState>>(typed_context, topic, core::qos::kCommand,
                                                                        [&](const VehicleState& m) {
                                                                          std::lock_guard lock(mutex);
                                                                          received.push_back(m);
                                                                        });
  // By IDL name, as MCAP schemas name the type.
  core::RawPublisher publisher(raw_context, topic, "ddc_msgs::msg::VehicleState", core::qos::kCommand);
  ASSERT_TRUE(eventually([&] { return publisher.matched_subscriptions() == 1; }));

  std::vector<std::uint8_t> garbage = {0x00, 0x07, 0x00, 0x00, 0x01, 0x02};
  EXPECT_FALSE(publisher.publish(garbage));  // not plain CDR: refused, nothing sent
  EXPECT_FALSE(publisher.publish(std::vector<std::uint8_t>{0x00, 0x01, 0x00, 0x00}));  // no body
  for (std::uint32_t i = 0; i < 10; ++i) ASSERT_TRUE(publisher.publish(serialized(state(50.0 + i, 7 * i))));
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return received.size() >= 10;
  }));
  std::this_thread::sleep_for(200ms);
  {
    std::lock_guard lock(mutex);
    ASSERT_EQ(received.size(), 10u);
    for (std::uint32_t i = 0; i < 10; ++i) {
      EXPECT_EQ(received[i], state(50.0 + i, 7 * i)) << "sample " << i;
    }
  }
  // The reader goes first. Destroyed the other way round, Fast DDS 2.9.1 once ran the reader's
  // initial ACKNACK into the same-process writer while it was being destroyed ("pure virtual
  // method called" under TSan: WriterProxy::perform_initial_ack_nack → process_acknack).
  subscription.reset();
}

TEST(RawPubSub, RawAndTypedEndpointsOfOneTypeAreRefusedInOneContext) {
  ddc::test::use_loopback_domain(2);
  {
    auto context = core::Context::create();
    core::Publisher<VehicleState> typed(context, core::dds_topic_name("a"), core::qos::kCommand);
    try {
      core::RawSubscription raw(context, core::dds_topic_name("b"), "ddc_msgs/msg/VehicleState", core::qos::kCommand,
                                [](const core::RawSample&) {});
      FAIL() << "a raw reader was created beside a typed writer of the same type";
    } catch (const core::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find("ddc_msgs::msg::dds_::VehicleState_"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("separate Contexts"), std::string::npos) << e.what();
    }
  }
  {
    auto context = core::Context::create();
    core::RawPublisher raw(context, core::dds_topic_name("a"), "ddc_msgs::msg::dds_::VehicleState_",
                           core::qos::kCommand);
    EXPECT_THROW(core::Subscription<VehicleState>(context, core::dds_topic_name("b"), core::qos::kCommand,
                                                  [](const VehicleState&) {}),
                 core::DdsError);
    // Raw endpoints of one type share the Context.
    core::RawSubscription other(context, core::dds_topic_name("c"), "ddc_msgs/msg/VehicleState", core::qos::kCommand,
                                [](const core::RawSample&) {});
  }
}

TEST(RawPubSub, UnknownTypeNamesAreUsedVerbatimAndMatchEachOther) {
  ddc::test::use_loopback_domain(1);
  auto a = core::Context::create();
  auto b = core::Context::create();
  const std::string topic = core::dds_topic_name("foreign");
  RawCollector collector;
  core::RawSubscription sub(b, topic, "other_pkg::msg::dds_::Thing_", core::qos::kEvent,
                            [&](const core::RawSample& s) { collector.add(s); });
  core::RawPublisher pub(a, topic, "other_pkg::msg::dds_::Thing_", core::qos::kEvent);
  EXPECT_EQ(pub.type_name(), "other_pkg::msg::dds_::Thing_");
  ASSERT_TRUE(eventually([&] { return pub.matched_subscriptions() == 1; }));
  const std::vector<std::uint8_t> bytes = {0x00, 0x01, 0x00, 0x00, 0xde, 0xad, 0xbe, 0xef};
  ASSERT_TRUE(pub.publish(bytes));
  ASSERT_TRUE(eventually([&] { return collector.samples().size() == 1; }));
  EXPECT_EQ(collector.samples()[0].data, bytes);
}

TEST(RawPubSub, EncapsulationCheckAndDeserializeNameTheProblem) {
  EXPECT_NE(core::check_encapsulation(std::vector<std::uint8_t>{0x00, 0x01}).find("shorter"), std::string::npos);
  EXPECT_NE(core::check_encapsulation(std::vector<std::uint8_t>{0x00, 0x0a, 0, 0, 1}).find("0x000a"),
            std::string::npos);
  EXPECT_EQ(core::check_encapsulation(std::vector<std::uint8_t>{0x00, 0x00, 0, 0, 1}), "");
  ddc_msgs::msg::VehicleStatePubSubType type;
  auto bytes = serialized(state(3.0, 1));
  bytes.resize(10);  // cut inside the body
  VehicleState decoded;
  EXPECT_FALSE(core::deserialize_raw(type, bytes, &decoded));
}

}  // namespace
