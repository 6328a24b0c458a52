// discovery_probe plain|super SECONDS: a Context with no endpoints of its own that, after SECONDS,
// prints the topic of every writer it has discovered, one per line. With ROS_DISCOVERY_SERVER set,
// `super` makes it a SUPER_CLIENT (ContextOptions::super_client), `plain` leaves it a CLIENT.
#include <chrono>
#include <cstdio>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "ddc/core/runtime/context.hpp"

namespace {

class WriterTopics : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard lock(mutex_);
    topics_.insert(info.info.topicName().to_string());
  }
  std::set<std::string> topics() {
    std::lock_guard lock(mutex_);
    return topics_;
  }

 private:
  std::mutex mutex_;
  std::set<std::string> topics_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || (std::string(argv[1]) != "plain" && std::string(argv[1]) != "super")) {
    std::fprintf(stderr, "usage: %s plain|super SECONDS\n", argv[0]);
    return 2;
  }
  WriterTopics listener;
  ddc::core::ContextOptions options;
  options.name = "discovery_probe";
  options.super_client = std::string(argv[1]) == "super";
  options.discovery_listener = &listener;
  auto context = ddc::core::Context::create(options);
  std::this_thread::sleep_for(std::chrono::duration<double>(std::stod(argv[2])));
  for (const std::string& topic : listener.topics()) std::printf("%s\n", topic.c_str());
  context.reset();
  return 0;
}
