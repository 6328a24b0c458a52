// Across hosts (issue 11, item 10): two network namespaces joined by a veth pair stand for two
// machines. plant_sim and both adapters run in one (CAN over UDP loopback inside it), the
// controller, dataset_recorder and trainer in the other, and DDS goes between them over real UDP
// on the veth only (a profile the test writes: UDPv4, interfaceWhiteList = the namespace's veth
// address; multicast discovery over a multicast route on the veth). The loop must close: the
// controller (pid1, 5 km/h, armed at activate) holds the car's speed, which it learns from the
// other namespace, and the recorder there records. Domains 48–54. Skipped where namespaces
// cannot be made.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iostream>
#include <sstream>

#include "netns.hpp"

namespace {

using namespace std::chrono_literals;
using ddc::test::ChildProcess;
using ddc::test::Finished;
using ddc::test::NetNamespace;
namespace fs = std::filesystem;

const std::string kSourceDir = DDC_SOURCE_DIR;
const std::string kDdcctl = DDC_DDCCTL_PATH;
const std::string kPlantSim = DDC_PLANT_SIM_PATH;
const std::string kVehicleAdapter = DDC_VEHICLE_CAN_ADAPTER_PATH;
const std::string kMuscleAdapter = DDC_MUSCLE_ACTUATOR_ADAPTER_PATH;
const std::string kController = DDC_CONTROLLER_PATH;
const std::string kRecorder = DDC_DATASET_RECORDER_PATH;
const std::string kTrainer = DDC_TRAINER_PATH;

constexpr int kDomainId = 48;
/// The /30 of the veth pair; it exists only inside the test's two namespaces.
const std::string kPlantHostAddress = "10.231.0.1";
const std::string kControlHostAddress = "10.231.0.2";
const std::string kRealTimeFactor = "5.0";
/// As bringup/sim.launch.yaml: staleness bounds keep their wall time at the real-time factor.
const std::string kTimeoutScale = "sim_timeout_scale:=" + kRealTimeFactor;
constexpr double kTargetKmh = 5.0;
/// README (real time, PID1 at 5 km/h): 5.79 km/h at 5 s, then 5.0–5.3 km/h.
constexpr double kHeldToleranceKmh = 1.0;
constexpr std::size_t kHeldSamples = 10;  // 2 s of sim time at the controller's 5 Hz
/// Wall-clock bound on discovery across the veth plus the approach (~5 s sim = 1 s wall at 5x).
constexpr auto kLoopDeadline = 90s;
constexpr std::size_t kMinStreamRows = 10;

std::string profile_for(const std::string& address) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
         "  <profiles>\n"
         "    <transport_descriptors>\n"
         "      <transport_descriptor>\n"
         "        <transport_id>veth</transport_id>\n"
         "        <type>UDPv4</type>\n"
         "        <interfaceWhiteList><address>" + address + "</address></interfaceWhiteList>\n"
         "      </transport_descriptor>\n"
         "    </transport_descriptors>\n"
         "    <participant profile_name=\"ddc_veth\" is_default_profile=\"true\">\n"
         "      <rtps>\n"
         "        <userTransports><transport_id>veth</transport_id></userTransports>\n"
         "        <useBuiltinTransports>false</useBuiltinTransports>\n"
         "      </rtps>\n"
         "    </participant>\n"
         "  </profiles>\n"
         "</dds>\n";
}

/// Every `<key>: <number>` at the start of a line of ddcctl's YAML output.
std::vector<double> values_of(const std::string& yaml, const std::string& key) {
  std::vector<double> out;
  std::istringstream in(yaml);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ": ", 0) == 0) out.push_back(std::stod(line.substr(key.size() + 2)));
  }
  return out;
}

std::size_t data_rows(const fs::path& csv) {
  std::ifstream in(csv);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n > 0 ? n - 1 : 0;  // minus the header
}

std::string tail(const std::string& text, std::size_t chars = 1500) {
  return text.size() <= chars ? text : "…" + text.substr(text.size() - chars);
}

class AcrossHosts : public ::testing::Test {
 protected:
  void SetUp() override {
    DDC_SKIP_WITHOUT_NETNS();
    unsetenv("ROS_DISCOVERY_SERVER");  // multicast discovery over the veth here
    unsetenv("ROS_SUPER_CLIENT");
  }

  /// One end of the veth pair in @p ns: address, up, a multicast route, the DDS profile.
  void attach(NetNamespace& ns, const std::string& veth, const std::string& address) {
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"addr", "add", address + "/30", "dev", veth},
          std::vector<std::string>{"link", "set", veth, "up"},
          std::vector<std::string>{"route", "add", "224.0.0.0/4", "dev", veth}}) {
      const auto error = ns.exec(args);
      ASSERT_FALSE(error.has_value()) << *error;
    }
    const fs::path profile = scratch_.path() / (ns.name() + ".xml");
    std::ofstream(profile) << profile_for(address);
    ns.set_env("FASTRTPS_DEFAULT_PROFILES_FILE", profile.string());
    ns.set_env("ROS_DOMAIN_ID", std::to_string(kDomainId));
    ns.set_working_directory(kSourceDir);  // the parameter files' config/… paths, as from the project root
  }

  ddc::test::ScratchDir scratch_;
};

TEST_F(AcrossHosts, ControllerInTheOtherNamespaceHoldsTheTargetSpeedOverTheVethPair) {
  NetNamespace plant_host("pa");
  NetNamespace control_host("pb");
  const std::string tag = std::to_string(getpid());
  const std::string veth_a = "ddcv" + tag + "a";
  const std::string veth_b = "ddcv" + tag + "b";
  const auto link = ddc::test::ip({"link", "add", veth_a, "netns", plant_host.name(), "type", "veth", "peer",
                                   "name", veth_b, "netns", control_host.name()});
  ASSERT_FALSE(link.has_value()) << *link;
  attach(plant_host, veth_a, kPlantHostAddress);
  attach(control_host, veth_b, kControlHostAddress);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(ddc::test::wait_for_carrier(plant_host, veth_a, 10s)) << veth_a << " has no carrier";
  ASSERT_TRUE(ddc::test::wait_for_carrier(control_host, veth_b, 10s)) << veth_b << " has no carrier";
  const std::string datasets = (scratch_.path() / "datasets").string();

  // The plant host: plant_sim on the wall clock, everything else on its `clock`.
  const auto on_sim_time = [](std::vector<std::string> args) {
    args.insert(args.end(), {"-p", "use_sim_time:=true", "-p", kTimeoutScale, "--activate"});
    return args;
  };
  auto plant = plant_host.spawn(
      kPlantSim, {"--params-file", "config/plant_sim.yaml", "-p", "real_time_factor:=" + kRealTimeFactor,
                  "--activate"});
  auto vehicle = plant_host.spawn(kVehicleAdapter, on_sim_time({"--params-file", "config/vehicle_can_adapter.yaml"}));
  auto muscle =
      plant_host.spawn(kMuscleAdapter, on_sim_time({"--params-file", "config/muscle_actuator_adapter.yaml"}));
  // The control host.
  auto controller = control_host.spawn(
      kController, on_sim_time({"--params-file", "config/controller.yaml", "-p", "mode:=pid1", "-p",
                                "target_kmh:=5.0", "-p", "arm_on_activate:=true"}));
  auto recorder = control_host.spawn(
      kRecorder, on_sim_time({"--params-file", "config/dataset_recorder.yaml", "-p", "root_dir:=" + datasets}));
  auto trainer = control_host.spawn(
      kTrainer, on_sim_time({"--params-file", "config/trainer.yaml", "-p",
                             "model_dir:=" + (scratch_.path() / "models").string()}));
  const auto outputs = [&] {
    return "\n--- plant_sim:\n" + tail(plant->output()) + "\n--- vehicle_can_adapter:\n" + tail(vehicle->output()) +
           "\n--- muscle_actuator_adapter:\n" + tail(muscle->output()) + "\n--- controller:\n" +
           tail(controller->output()) + "\n--- dataset_recorder:\n" + tail(recorder->output());
  };

  // controller/status, read in the control host: its speed is the plant host's vehicle/state.
  // A loaded machine can delay a CAN frame past the adapter's stale timeout (0.1 s of wall time
  // at any factor): vehicle/state goes invalid for a moment, and the controller releases and
  // stays released until re-armed, as it must. The test then re-arms it as an operator would
  // (through ddcctl, across the veth) and says so.
  std::vector<double> speeds;
  std::vector<double> stamps_s;
  bool held = false;
  std::size_t rearms = 0;
  const auto releases = [&] {
    std::size_t n = 0;
    const std::string out = controller->output();
    for (auto at = out.find("released: "); at != std::string::npos; at = out.find("released: ", at + 1)) ++n;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + kLoopDeadline;
  while (!held && std::chrono::steady_clock::now() < deadline) {
    if (releases() > rearms) {
      const Finished rearm = control_host.run(
          kDdcctl, {"--timeout", "10", "service", "call", "controller/rearm", "ddc_srvs/srv/Trigger"}, 30s);
      std::cout << "the controller released (" << releases() << " so far): re-arm: " << rearm.output;
      if (rearm.exit_code == 0) rearms = releases();
    }
    const Finished echo = control_host.run(
        kDdcctl, {"--timeout", "10", "topic", "echo", "controller/status", "--count", std::to_string(kHeldSamples)},
        30s);
    const std::vector<double> batch = values_of(echo.output, "speed_kmh");
    const std::vector<double> secs = values_of(echo.output, "  sec");
    speeds.insert(speeds.end(), batch.begin(), batch.end());
    stamps_s.insert(stamps_s.end(), secs.begin(), secs.end());
    held = batch.size() == kHeldSamples && std::all_of(batch.begin(), batch.end(), [](double v) {
             return std::abs(v - kTargetKmh) <= kHeldToleranceKmh;
           });
  }
  std::ostringstream seen;
  for (double v : speeds) seen << v << " ";
  ASSERT_TRUE(held) << "no " << kHeldSamples << " consecutive controller/status samples within " << kHeldToleranceKmh
                    << " km/h of " << kTargetKmh << " km/h in " << kLoopDeadline.count()
                    << " s; speeds seen: " << seen.str() << outputs();
  RecordProperty("controller_status_speeds_kmh", seen.str());
  RecordProperty("controller_rearms", static_cast<int>(rearms));
  ASSERT_FALSE(stamps_s.empty());
  EXPECT_LT(*std::max_element(stamps_s.begin(), stamps_s.end()), 1.0e6)
      << "controller/status is not stamped with plant_sim's sim time";

  // A service call across the veth, and the trainer up in the control host.
  const Finished plant_state = control_host.run(kDdcctl, {"--timeout", "10", "lifecycle", "get", "plant_sim"}, 30s);
  EXPECT_EQ(plant_state.output, "active [3]\n") << ddc::test::describe(plant_state);
  const Finished trainer_state = control_host.run(kDdcctl, {"--timeout", "10", "lifecycle", "get", "trainer"}, 30s);
  EXPECT_EQ(trainer_state.output, "active [3]\n") << ddc::test::describe(trainer_state);

  // The recorder's session (closed by its shutdown) has the stream of both hosts' topics.
  recorder->signal(SIGTERM);
  const Finished recorded = recorder->wait(20s);
  EXPECT_EQ(recorded.exit_code, 0) << ddc::test::describe(recorded);
  std::vector<fs::path> sessions;
  for (const auto& entry : fs::directory_iterator(datasets)) {
    if (entry.is_directory()) sessions.push_back(entry.path());
  }
  ASSERT_EQ(sessions.size(), 1u) << "sessions in " << datasets;
  const fs::path stream = sessions[0] / "stream.csv";
  EXPECT_GE(data_rows(stream), kMinStreamRows) << stream << "\n" << tail(recorded.output);
}

}  // namespace
