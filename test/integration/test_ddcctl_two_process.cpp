// Two processes over loopback DDS: ddc_example_talker (spawned) driven and inspected by ddcctl
// (spawned), plus a test-process writer for malformed samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>

#include "eventually.hpp"
#include "ddc/core/runtime/convert.hpp"
#include "ddc/core/runtime/node.hpp"
#include "process.hpp"

namespace {

using ddc::test::eventually;

using namespace std::chrono_literals;
using ddc::test::ChildProcess;
using ddc::test::Finished;

const std::string kTalker = DDC_TALKER_PATH;
const std::string kDdcctl = DDC_DDCCTL_PATH;
/// Bound on discovery plus one request: discovery outliers of ~3 s happen (notes §3).
/// Generous: under TSan on a loaded 2-core machine discovery alone took more than 10 s. Only a
/// bound: a passing call returns as soon as its reply arrives.
const std::string kTimeout = "30";
constexpr auto kChildTimeout = 90s;

Finished ddcctl(std::vector<std::string> args) {
  args.insert(args.begin(), {"--timeout", kTimeout});
  return ddc::test::run(kDdcctl, args, kChildTimeout);
}

std::string describe(const Finished& f) {
  return "exit " + std::to_string(f.exit_code) + (f.timed_out ? " (killed at the deadline)" : "") + ", output:\n" +
         f.output;
}

std::string lifecycle_state(const std::string& node) {
  const Finished f = ddcctl({"lifecycle", "get", node});
  EXPECT_EQ(f.exit_code, 0) << describe(f);
  return f.output;
}

TEST(DdcctlTwoProcess, DrivesTalkerThroughEveryLifecycleStateAndReadsEachBack) {
  ddc::test::use_loopback_domain(141);
  ChildProcess talker(kTalker, {});
  EXPECT_EQ(lifecycle_state("talker"), "unconfigured [1]\n");
  const std::vector<std::pair<std::string, std::string>> steps = {
      {"configure", "inactive [2]\n"},  {"activate", "active [3]\n"}, {"deactivate", "inactive [2]\n"},
      {"cleanup", "unconfigured [1]\n"}, {"shutdown", "finalized [4]\n"}};
  for (const auto& [transition, expected] : steps) {
    const Finished set = ddcctl({"lifecycle", "set", "talker", transition});
    ASSERT_EQ(set.exit_code, 0) << transition << ": " << describe(set);
    EXPECT_EQ(lifecycle_state("talker"), expected) << "after " << transition;
  }
}

TEST(DdcctlTwoProcess, WorksOverTheSharedMemoryOnlyProfile) {
  ddc::test::use_loopback_domain(162);
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", DDC_SHM_PROFILE, 1);
  ChildProcess talker(kTalker, {});
  ASSERT_EQ(ddcctl({"lifecycle", "set", "talker", "configure"}).exit_code, 0);
  ASSERT_EQ(ddcctl({"lifecycle", "set", "talker", "activate"}).exit_code, 0);
  EXPECT_EQ(lifecycle_state("talker"), "active [3]\n");
  const Finished f = ddcctl({"topic", "echo", "counter", "--once"});
  EXPECT_EQ(f.exit_code, 0) << describe(f);
  EXPECT_NE(f.output.find("text: 'hello "), std::string::npos) << f.output;
}

TEST(DdcctlTwoProcess, AcceptsTransitionIdsAndRefusesInvalidTransitionsWithTheReason) {
  ddc::test::use_loopback_domain(142);
  ChildProcess talker(kTalker, {});
  const Finished invalid = ddcctl({"lifecycle", "set", "talker", "activate"});
  EXPECT_EQ(invalid.exit_code, 1) << describe(invalid);
  EXPECT_NE(invalid.output.find("cannot 'activate' from 'unconfigured'"), std::string::npos) << invalid.output;
  const Finished by_id = ddcctl({"lifecycle", "set", "talker", "1"});  // configure
  EXPECT_EQ(by_id.exit_code, 0) << describe(by_id);
  const Finished list = ddcctl({"lifecycle", "list", "talker"});
  EXPECT_EQ(list.exit_code, 0) << describe(list);
  EXPECT_NE(list.output.find("- activate [3]"), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("- cleanup [2]"), std::string::npos) << list.output;
  EXPECT_EQ(list.output.find("- configure"), std::string::npos) << list.output;
}

TEST(DdcctlTwoProcess, SetsParameterAndSeesRejectedValuesRefusedWithTheirReason) {
  ddc::test::use_loopback_domain(143);
  ChildProcess talker(kTalker, {"--param", "rate_hz:=4.0"});
  Finished f = ddcctl({"param", "get", "talker", "rate_hz"});
  EXPECT_EQ(f.output, "double value is: 4.0\n") << describe(f);

  f = ddcctl({"param", "set", "talker", "rate_hz", "25"});
  EXPECT_EQ(f.exit_code, 0) << describe(f);
  f = ddcctl({"param", "get", "talker", "rate_hz"});
  EXPECT_EQ(f.output, "double value is: 25.0\n") << describe(f);

  f = ddcctl({"param", "set", "talker", "prefix", "''"});
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  EXPECT_NE(f.output.find("prefix must not be empty"), std::string::npos) << f.output;

  f = ddcctl({"param", "set", "talker", "rate_hz", "5000"});
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  EXPECT_NE(f.output.find("rate_hz = 5000"), std::string::npos) << f.output;

  f = ddcctl({"param", "set", "talker", "topic", "other"});
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  EXPECT_NE(f.output.find("topic"), std::string::npos) << f.output;

  f = ddcctl({"param", "get", "talker", "rate_hz"});
  EXPECT_EQ(f.output, "double value is: 25.0\n") << "rejected sets must not change anything: " << describe(f);

  f = ddcctl({"param", "describe", "talker", "rate_hz"});
  EXPECT_NE(f.output.find("Min value: 0.1"), std::string::npos) << describe(f);
  EXPECT_NE(f.output.find("Max value: 1000.0"), std::string::npos) << describe(f);

  f = ddcctl({"param", "dump", "talker"});
  EXPECT_NE(f.output.find("talker:\n  ros__parameters:\n"), std::string::npos) << describe(f);
  EXPECT_NE(f.output.find("    rate_hz: 25.0\n"), std::string::npos) << describe(f);
  EXPECT_NE(f.output.find("    prefix: 'hello'\n"), std::string::npos) << describe(f);
}

TEST(DdcctlTwoProcess, TopicListShowsTheOtherProcessTopicsAndTypes) {
  ddc::test::use_loopback_domain(144);
  ChildProcess talker(kTalker, {"--activate", "--param", "rate_hz:=10"});
  // Wait for the node's services first, so the spin time only has to collect its topics.
  const Finished ready = ddcctl({"lifecycle", "get", "talker"});
  ASSERT_EQ(ready.exit_code, 0) << describe(ready);
  const Finished f = ddcctl({"topic", "list", "-t"});
  EXPECT_EQ(f.exit_code, 0) << describe(f);
  EXPECT_NE(f.output.find("counter [ddc_msgs/msg/Counter] 1 publisher, 0 subscribers"), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("talker/transition_event [ddc_msgs/msg/TransitionEvent]"), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("parameter_events [rcl_interfaces/msg/ParameterEvent]"), std::string::npos) << f.output;
  const Finished nodes = ddcctl({"node", "list"});
  EXPECT_EQ(nodes.output, "talker\n") << describe(nodes);
  const Finished info = ddcctl({"topic", "info", "counter"});
  EXPECT_EQ(info.exit_code, 0) << describe(info);
  EXPECT_NE(info.output.find("Type: ddc_msgs/msg/Counter (DDS ddc_msgs::msg::dds_::Counter_)"), std::string::npos)
      << info.output;
  EXPECT_NE(info.output.find("Publisher count: 1\nSubscription count: 0"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("publisher  participant 'talker' reliable, volatile"), std::string::npos) << info.output;
  // The rate itself is wall-clock timing (bench material); here only that hz measures one.
  const Finished hz = ddcctl({"topic", "hz", "counter", "--duration", "3"});
  EXPECT_EQ(hz.exit_code, 0) << describe(hz);
  EXPECT_NE(hz.output.find("average rate: "), std::string::npos) << hz.output;
}

TEST(DdcctlTwoProcess, TopicEchoOncePrintsOneSampleAsYaml) {
  ddc::test::use_loopback_domain(145);
  ChildProcess talker(kTalker, {"--activate", "--param", "rate_hz:=20", "--param", "prefix:=echo me"});
  const Finished f = ddcctl({"topic", "echo", "counter", "--once"});
  ASSERT_EQ(f.exit_code, 0) << describe(f);
  EXPECT_NE(f.output.find("stamp:\n  sec: "), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("count: "), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("text: 'echo me "), std::string::npos) << f.output;
  EXPECT_EQ(std::count(f.output.begin(), f.output.end(), '-'), 3) << "exactly one '---' separator: " << f.output;
}

TEST(DdcctlTwoProcess, RequestToMissingNodeTimesOutWithClearErrorAndNonZeroExit) {
  ddc::test::use_loopback_domain(146);
  const Finished f = ddc::test::run(kDdcctl, {"--timeout", "1", "lifecycle", "get", "ghost"}, kChildTimeout);
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  EXPECT_NE(f.output.find("node 'ghost' not found on ROS_DOMAIN_ID 146 within 1 s"), std::string::npos) << f.output;
  const Finished echo = ddc::test::run(kDdcctl, {"--timeout", "1", "topic", "echo", "nothing", "--once"}, kChildTimeout);
  EXPECT_EQ(echo.exit_code, 1) << describe(echo);
  EXPECT_NE(echo.output.find("no publisher of topic 'nothing' within 1 s"), std::string::npos) << echo.output;
}

TEST(DdcctlTwoProcess, ServerThatDisappearsMidRequestGivesABoundedError) {
  ddc::test::use_loopback_domain(147);
  // on_configure takes 20 s, so the change_state request is pending when the talker is killed.
  ChildProcess talker(kTalker, {"--param", "configure_delay_ms:=20000"});
  const Finished ready = ddcctl({"lifecycle", "get", "talker"});
  ASSERT_EQ(ready.exit_code, 0) << describe(ready);
  ChildProcess request(kDdcctl, {"--timeout", "40", "lifecycle", "set", "talker", "configure"});
  // Killed once the request has reached it (it runs on_configure), however slow the machine.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (talker.output().find("configure: simulated start-up") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_NE(talker.output().find("configure: simulated start-up"), std::string::npos) << talker.output();
  talker.signal(SIGKILL);
  const Finished f = request.wait(kChildTimeout);
  EXPECT_FALSE(f.timed_out) << describe(f);
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  // The 5 s participant lease expires long before the 40 s call timeout.
  EXPECT_NE(f.output.find("went away before replying"), std::string::npos) << f.output;
}

TEST(DdcctlTwoProcess, NodeTakesParametersFromAFileAndShutsDownCleanlyOnSigterm) {
  ddc::test::use_loopback_domain(149);
  char path[] = "/tmp/ddc_test_params_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string yaml = "/**:\n  ros__parameters:\n    prefix: from_file\ntalker:\n  ros__parameters:\n    rate_hz: 7.5\n";
  ASSERT_EQ(write(fd, yaml.data(), yaml.size()), static_cast<ssize_t>(yaml.size()));
  close(fd);
  ChildProcess talker(kTalker, {"--params-file", path, "--activate"});
  Finished f = ddcctl({"param", "get", "talker", "rate_hz"});
  EXPECT_EQ(f.output, "double value is: 7.5\n") << describe(f);
  f = ddcctl({"param", "get", "talker", "prefix"});
  EXPECT_EQ(f.output, "string value is: from_file\n") << describe(f);
  talker.signal(SIGTERM);
  const Finished stopped = talker.wait(kChildTimeout);
  std::remove(path);
  EXPECT_EQ(stopped.exit_code, 0) << describe(stopped);
  EXPECT_NE(stopped.output.find("received SIGTERM, shutting down"), std::string::npos) << stopped.output;
  EXPECT_NE(stopped.output.find("shuttingdown -> finalized"), std::string::npos) << stopped.output;
}

TEST(DdcctlTwoProcess, NodeRefusesToStartWithABadParameterFileNamingFileAndLine) {
  ddc::test::use_loopback_domain(150);
  char path[] = "/tmp/ddc_test_params_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const std::string yaml = "talker:\n  ros__parameters:\n    rate_hz: 5000.0\n";
  ASSERT_EQ(write(fd, yaml.data(), yaml.size()), static_cast<ssize_t>(yaml.size()));
  close(fd);
  const Finished f = ddc::test::run(kTalker, {"--params-file", path}, kChildTimeout);
  std::remove(path);
  EXPECT_EQ(f.exit_code, 1) << describe(f);
  EXPECT_NE(f.output.find("rate_hz = 5000.0: must be in [0.1, 1000.0] (" + std::string(path) + ":3)"), std::string::npos)
      << f.output;
}

// --- malformed samples -------------------------------------------------------------------------

/// A TopicDataType that writes arbitrary bytes under another type's name, to feed readers
/// payloads their type cannot deserialize.
class RawBytesType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawBytesType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = 4 + 4096;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto& bytes = *static_cast<std::vector<uint8_t>*>(data);
    if (bytes.size() + 4 > payload->max_size) return false;
    const uint8_t header[4] = {0x00, 0x01, 0x00, 0x00};  // CDR little endian
    std::copy(header, header + 4, payload->data);
    std::copy(bytes.begin(), bytes.end(), payload->data + 4);
    payload->length = static_cast<uint32_t>(bytes.size() + 4);
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto size = static_cast<std::vector<uint8_t>*>(data)->size();
    return [size] { return static_cast<uint32_t>(size + 4); };
  }
  void* createData() override { return new std::vector<uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

class CounterListener : public ddc::core::Node {
 public:
  CounterListener(std::shared_ptr<ddc::core::Context> c, ddc::core::NodeOptions o) : Node(std::move(c), std::move(o)) {
    subscription_ = create_subscription<ddc_msgs::msg::Counter>(
        "garbage", ddc::core::qos::kCommand, [this](const ddc_msgs::msg::Counter& m) { texts_.push_back(m.text()); });
  }
  std::vector<std::string> texts() {
    std::vector<std::string> copy;
    executor().run_sync([&] { copy = texts_; }, 5s);
    return copy;
  }
  std::shared_ptr<ddc::core::Subscription<ddc_msgs::msg::Counter>> subscription_;

 private:
  std::vector<std::string> texts_;
};

TEST(DdcctlTwoProcess, MalformedSamplesDoNotCrashSubscribersInEitherProcess) {
  ddc::test::use_loopback_domain(148);
  ChildProcess echo(kDdcctl, {"--timeout", "30", "topic", "echo", "garbage", "--once"});
  auto node_context = ddc::core::Context::create();
  auto listener = ddc::core::make_node<CounterListener>(node_context, {.name = "listener", .parameter_overrides = {}});

  // The garbage comes from its own participant: one type name can map to one TypeSupport only.
  auto garbage_context = ddc::core::Context::create();
  eprosima::fastdds::dds::TypeSupport raw(new RawBytesType("ddc_msgs::msg::dds_::Counter_"));
  ddc::core::detail::WriterEntity garbage(garbage_context, "rt/garbage", raw, ddc::core::qos::kCommand);
  ddc::core::Publisher<ddc_msgs::msg::Counter> valid(ddc::core::Context::create(), "rt/garbage", ddc::core::qos::kCommand);
  ASSERT_TRUE(eventually([&] { return garbage.matched() == 2 && valid.matched_subscriptions() == 2; }, 20s))
      << "writers not matched with the node and ddcctl within 20 s";

  std::mt19937 random(7);
  for (int i = 0; i < 200; ++i) {
    std::vector<uint8_t> bytes(static_cast<std::size_t>(random() % 64));
    for (auto& b : bytes) b = static_cast<uint8_t>(random());
    if (i % 10 == 0 && bytes.size() >= 16) {  // a string length far beyond the payload
      bytes[12] = bytes[13] = bytes[14] = 0xff;
      bytes[15] = 0x7f;
    }
    garbage.write(&bytes);
  }
  ddc_msgs::msg::Counter message;
  message.count(1);
  message.text("valid after garbage");
  ASSERT_TRUE(valid.publish(message));

  ASSERT_TRUE(eventually([&] {
    const auto t = listener->texts();
    return std::find(t.begin(), t.end(), "valid after garbage") != t.end();
  })) << "the node never received the valid sample";
  const Finished f = echo.wait(kChildTimeout);
  EXPECT_EQ(f.exit_code, 0) << describe(f);
  EXPECT_NE(f.output.find("text: 'valid after garbage'"), std::string::npos) << f.output;
}

}  // namespace
