// Discovery without multicast (issue 11, item 9): inside a network namespace where multicast is
// unavailable, a pair that relies on multicast discovery finds nothing, and the same pair finds
// each other and exchanges data through a Fast DDS discovery server (ROS_DISCOVERY_SERVER), with
// ddcctl (a SUPER_CLIENT) listing the graph. Domains 40–47. Skipped where namespaces cannot be made.
//
// "Multicast unavailable": the namespace has only `lo` and no multicast route, which alone is not
// enough (Fast DDS names the outgoing interface, and Linux then sends multicast on it without a
// route: a multicast pair discovered in such a namespace, measured), so it also allows no group
// membership (net.ipv4.igmp_max_memberships = 0): nothing joins 239.255.0.1, as on a network that
// drops multicast. Every process uses the containers' profile (docker/fastdds_udp.xml: UDPv4 only),
// since Fast DDS's builtin shared-memory transport would cross the namespace boundary.
#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>
#include <sstream>
#include <thread>

#include "netns.hpp"

namespace {

using namespace std::chrono_literals;
using ddc::test::ChildProcess;
using ddc::test::Finished;
using ddc::test::NetNamespace;

const std::string kTalker = DDC_TALKER_PATH;
const std::string kDdcctl = DDC_DDCCTL_PATH;
const std::string kProbe = DDC_DISCOVERY_PROBE_PATH;
const std::string kPlantSim = DDC_PLANT_SIM_PATH;
const std::string kVehicleAdapter = DDC_VEHICLE_CAN_ADAPTER_PATH;
const std::string kServer = DDC_FAST_DISCOVERY_SERVER;  // "" when fastdds-tools is not installed
const std::string kSourceDir = DDC_SOURCE_DIR;
const std::string kServerAddress = "127.0.0.1:11811";
/// Seconds ddcctl waits for discovery plus one sample or reply (the server adds ~1 s, notes §3).
const std::string kDdcctlTimeout = "8";
constexpr auto kRunTimeout = 30s;
/// Bound on the first valid vehicle/state through the server (a few seconds when quiet).
constexpr auto kValidStateDeadline = 60s;

/// A namespace where multicast discovery cannot work (see the file comment); UDPv4-only profile.
std::unique_ptr<NetNamespace> namespace_without_multicast(const std::string& tag, int domain_id) {
  auto ns = std::make_unique<NetNamespace>(tag);
  const Finished sysctl =
      ns->run("/bin/sh", {"-c", "echo 0 > /proc/sys/net/ipv4/igmp_max_memberships"}, 10s);
  if (sysctl.exit_code != 0) throw std::runtime_error("igmp_max_memberships: " + sysctl.output);
  ns->set_env("ROS_DOMAIN_ID", std::to_string(domain_id));
  ns->set_env("FASTRTPS_DEFAULT_PROFILES_FILE", DDC_CONTAINER_PROFILE);
  return ns;
}

/// Starts the server on @p listen:11811 and waits until it listens (as compose.yaml's healthcheck).
std::unique_ptr<ChildProcess> start_server(NetNamespace& ns, const std::string& listen = "127.0.0.1") {
  auto server = ns.spawn(kServer, {"-i", "0", "-l", listen, "-p", "11811"});
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (ns.run("/bin/sh", {"-c", "grep -q ':2E23 ' /proc/net/udp"}, 10s).exit_code != 0) {  // 11811
    if (std::chrono::steady_clock::now() > deadline) {
      throw std::runtime_error("the discovery server does not listen on " + listen + ":11811:\n" + server->output());
    }
    std::this_thread::sleep_for(50ms);
  }
  ns.set_env("ROS_DISCOVERY_SERVER", kServerAddress);
  return server;
}

Finished ddcctl(const NetNamespace& ns, std::vector<std::string> args) {
  args.insert(args.begin(), {"--timeout", kDdcctlTimeout});
  return ns.run(kDdcctl, args, kRunTimeout);
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

bool has_line(const std::string& text, const std::string& line) {
  const auto all = lines(text);
  return std::find(all.begin(), all.end(), line) != all.end();
}

class DiscoveryServer : public ::testing::Test {
 protected:
  void SetUp() override {
    DDC_SKIP_WITHOUT_NETNS();
    if (kServer.empty()) GTEST_SKIP() << "fast-discovery-server (fastdds-tools) is not installed";
  }
};

TEST_F(DiscoveryServer, MulticastDiscoveryFindsNothingWhereMulticastIsUnavailable) {
  auto ns = namespace_without_multicast("mc", 40);
  const Finished routes = ns->run(ddc::test::ip_program(), {"route", "show", "table", "all"}, 10s);
  EXPECT_EQ(routes.output.find("224.0.0.0"), std::string::npos) << "a multicast route:\n" << routes.output;
  auto talker = ns->spawn(kTalker, {"--activate", "--param", "rate_hz:=20"});
  const Finished echo = ddcctl(*ns, {"topic", "echo", "counter", "--once"});
  EXPECT_EQ(echo.exit_code, 1) << "discovered without multicast or a server: " << ddc::test::describe(echo);
  EXPECT_NE(echo.output.find("no publisher of topic 'counter'"), std::string::npos) << echo.output;
  EXPECT_NE(talker->output().find("activating -> active"), std::string::npos)
      << "the talker itself did not come up:\n" << talker->output();
}

TEST_F(DiscoveryServer, TalkerAndDdcctlExchangeDataThroughTheServer) {
  auto ns = namespace_without_multicast("ds", 41);
  auto server = start_server(*ns);
  auto talker = ns->spawn(kTalker, {"--activate", "--param", "rate_hz:=20"});
  const Finished echo = ddcctl(*ns, {"topic", "echo", "counter", "--once"});
  ASSERT_EQ(echo.exit_code, 0) << ddc::test::describe(echo) << "\ntalker:\n" << talker->output()
                               << "\nserver:\n" << server->output();
  EXPECT_NE(echo.output.find("text: 'hello "), std::string::npos) << echo.output;
  const Finished state = ddcctl(*ns, {"lifecycle", "get", "talker"});
  EXPECT_EQ(state.output, "active [3]\n") << ddc::test::describe(state);
}

TEST_F(DiscoveryServer, DdcctlListsTheTopicsAndNodesOfOthersThroughTheServer) {
  auto ns = namespace_without_multicast("ls", 42);
  auto server = start_server(*ns);
  auto talker = ns->spawn(kTalker, {"--activate", "--param", "rate_hz:=20"});
  // The node's services first: the spin time of `list` then only has to collect its endpoints.
  ASSERT_EQ(ddcctl(*ns, {"lifecycle", "get", "talker"}).exit_code, 0);
  // Each ddcctl is a new participant that learns the graph from the server within its spin
  // time; under TSan 3 s was once too short for `node list`: a few fresh tries, as a user would.
  const auto listing = [&](const std::string& what, const std::vector<std::string>& wanted) {
    Finished last;
    for (int attempt = 0; attempt < 3; ++attempt) {
      last = ddcctl(*ns, {"--spin-time", "3", what, "list"});
      if (last.exit_code == 0 &&
          std::all_of(wanted.begin(), wanted.end(), [&](const std::string& w) { return has_line(last.output, w); })) {
        break;
      }
    }
    return last;
  };
  const Finished topics = listing("topic", {"counter", "talker/transition_event"});
  EXPECT_EQ(topics.exit_code, 0) << ddc::test::describe(topics);
  EXPECT_TRUE(has_line(topics.output, "counter")) << topics.output;
  EXPECT_TRUE(has_line(topics.output, "talker/transition_event")) << topics.output;
  const Finished nodes = listing("node", {"talker"});
  EXPECT_EQ(nodes.exit_code, 0) << ddc::test::describe(nodes);
  EXPECT_TRUE(has_line(nodes.output, "talker")) << nodes.output;
}

TEST_F(DiscoveryServer, OnlyASuperClientLearnsTheWritersOfOtherParticipants) {
  // A plain CLIENT is told only about endpoints matching its own (it has none), a SUPER_CLIENT
  // about every endpoint: the reason ddcctl sets ContextOptions::super_client.
  auto ns = namespace_without_multicast("sc", 43);
  auto server = start_server(*ns);
  auto talker = ns->spawn(kTalker, {"--activate", "--param", "rate_hz:=20"});
  ASSERT_EQ(ddcctl(*ns, {"lifecycle", "get", "talker"}).exit_code, 0) << "the talker was not discovered";
  auto plain = ns->spawn(kProbe, {"plain", "4"});
  auto super = ns->spawn(kProbe, {"super", "4"});
  const Finished plain_seen = plain->wait(kRunTimeout);
  const Finished super_seen = super->wait(kRunTimeout);
  ASSERT_EQ(super_seen.exit_code, 0) << ddc::test::describe(super_seen);
  ASSERT_EQ(plain_seen.exit_code, 0) << ddc::test::describe(plain_seen);
  EXPECT_TRUE(has_line(super_seen.output, "rt/counter")) << super_seen.output;
  EXPECT_FALSE(has_line(plain_seen.output, "rt/counter")) << plain_seen.output;
}

TEST_F(DiscoveryServer, PlantSimAndVehicleAdapterExchangeDataThroughTheServer) {
  auto ns = namespace_without_multicast("st", 44);
  auto server = start_server(*ns);
  ns->set_working_directory(kSourceDir);  // the parameter files' config/… paths, as from the project root
  auto plant = ns->spawn(kPlantSim, {"--params-file", "config/plant_sim.yaml", "--activate"});
  auto adapter = ns->spawn(kVehicleAdapter, {"--params-file", "config/vehicle_can_adapter.yaml", "-p",
                                             "use_sim_time:=true", "--activate"});
  // vehicle/state is stamped with plant_sim's clock: the adapter got both the clock (DDS, from
  // plant_sim) and the CAN frames (UDP loopback), and ddcctl got the state from the adapter.
  // Not every sample is valid: on a loaded machine a frame may come later than the adapter's
  // stale timeout (0.1 s), and the adapter then says valid: false until the next one (measured:
  // 2 of 150 samples under load 15). So batches of samples until one is valid, within a bound.
  Finished echo;
  const auto deadline = std::chrono::steady_clock::now() + kValidStateDeadline;
  do {
    echo = ddcctl(*ns, {"topic", "echo", "vehicle/state", "--count", "20"});
  } while (echo.output.find("valid: true") == std::string::npos && std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(echo.exit_code, 0) << ddc::test::describe(echo) << "\nplant_sim:\n" << plant->output()
                               << "\nadapter:\n" << adapter->output();
  EXPECT_NE(echo.output.find("valid: true"), std::string::npos) << echo.output << "\nadapter:\n" << adapter->output();
}

}  // namespace

namespace {

TEST_F(DiscoveryServer, NodesInTwoNamespacesFindEachOtherThroughAServerListeningOnAnyAddress) {
  // The compose topology: the server (`-l 0.0.0.0`, as the `discovery` service) and the talker on
  // one host, ddcctl on another, joined by a veth pair; no multicast on either.
  auto server_host = namespace_without_multicast("ha", 45);
  auto other_host = namespace_without_multicast("hb", 45);
  const std::string tag = std::to_string(getpid());
  const auto link = ddc::test::ip({"link", "add", "ddcd" + tag + "a", "netns", server_host->name(), "type", "veth",
                                   "peer", "name", "ddcd" + tag + "b", "netns", other_host->name()});
  ASSERT_FALSE(link.has_value()) << *link;
  for (const auto& [ns, address, veth] : {std::tuple{server_host.get(), "10.231.1.1/30", "ddcd" + tag + "a"},
                                          std::tuple{other_host.get(), "10.231.1.2/30", "ddcd" + tag + "b"}}) {
    for (const std::vector<std::string>& args : {std::vector<std::string>{"addr", "add", address, "dev", veth},
                                                 std::vector<std::string>{"link", "set", veth, "up"}}) {
      const auto error = ns->exec(args);
      ASSERT_FALSE(error.has_value()) << *error;
    }
  }
  for (const auto& [ns, veth] : {std::pair{server_host.get(), "ddcd" + tag + "a"}, std::pair{other_host.get(), "ddcd" + tag + "b"}}) {
    ASSERT_TRUE(ddc::test::wait_for_carrier(*ns, veth, 10s)) << veth << " has no carrier";
  }
  auto server = start_server(*server_host, "0.0.0.0");
  server_host->set_env("ROS_DISCOVERY_SERVER", "10.231.1.1:11811");
  other_host->set_env("ROS_DISCOVERY_SERVER", "10.231.1.1:11811");
  auto talker = server_host->spawn(kTalker, {"--activate", "--param", "rate_hz:=20"});
  const Finished echo = ddcctl(*other_host, {"topic", "echo", "counter", "--once"});
  ASSERT_EQ(echo.exit_code, 0) << ddc::test::describe(echo) << "\ntalker:\n" << talker->output();
  EXPECT_NE(echo.output.find("text: 'hello "), std::string::npos) << echo.output;
  const Finished topics = ddcctl(*other_host, {"--spin-time", "3", "topic", "list"});
  EXPECT_TRUE(has_line(topics.output, "counter")) << ddc::test::describe(topics);
}

}  // namespace
