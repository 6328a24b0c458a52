// docker/compose.yaml runs the stack of bringup/sim.launch.yaml: the same nodes, executables,
// parameter files and overrides, plus the container plumbing (discovery server, CAN over UDP
// between containers, named volumes); with the docker/compose.secure.yaml override, the stack of
// bringup/sim_secure.launch.yaml, each container with only its own identity. Static: nothing is
// started.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "stack_description.hpp"

namespace {

namespace fs = std::filesystem;
using ddc::test::ComposeExtras;
using ddc::test::StackDescription;

const fs::path kSourceDir = DDC_SOURCE_DIR;
const fs::path kLaunchFile = kSourceDir / "bringup/sim.launch.yaml";
const fs::path kComposeFile = kSourceDir / "docker/compose.yaml";
const fs::path kSecureLaunchFile = kSourceDir / "bringup/sim_secure.launch.yaml";
const fs::path kSecureComposeFile = kSourceDir / "docker/compose.secure.yaml";
/// Where compose.secure.yaml puts the keystore in every container: security:= of the launch file.
const std::string kContainerKeystore = "/var/lib/ddc/keys";
/// The launch file's data_dir in the containers: datasets/ and models/ are named volumes there.
const std::string kContainerDataDir = "/var/lib/ddc";
const std::string kDiscoveryServer = "discovery:11811";
/// Overrides that exist only because plant_sim and the adapter are two hosts on a bridge network.
const ddc::test::ContainerOnlyParams kContainerOnly = {
    {"plant_sim", {"udp.bind_host", "udp.remote_host"}},
    {"vehicle_can_adapter", {"udp.bind_host"}},
    {"foxglove_bridge", {"address"}},  // 0.0.0.0 behind the host-loopback port mapping
};

StackDescription launch_stack(const fs::path& file = kLaunchFile) {
  return ddc::test::read_launch_file(file, "bringup", {{"data_dir", kContainerDataDir}});
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += "  " + l + "\n";
  return s;
}

bool mentions(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A scratch copy of a file with one edit, removed at the end of the test.
class EditedCopy {
 public:
  EditedCopy(const fs::path& original, const std::string& name) {
    char dir[] = "/tmp/ddc_static_XXXXXX";
    if (mkdtemp(dir) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = dir;
    path_ = dir_ / name;
    text_ = read_text(original);
  }
  ~EditedCopy() { fs::remove_all(dir_); }
  EditedCopy(const EditedCopy&) = delete;
  EditedCopy& operator=(const EditedCopy&) = delete;

  /// Replaces the one occurrence of @p from (the test fails if there is not exactly one).
  void replace(const std::string& from, const std::string& to) {
    const std::size_t at = text_.find(from);
    ASSERT_NE(at, std::string::npos) << "'" << from << "' not in the original";
    ASSERT_EQ(text_.find(from, at + 1), std::string::npos) << "'" << from << "' more than once";
    text_.replace(at, from.size(), to);
  }
  void append(const std::string& text) { text_ += text; }
  const fs::path& write() {
    std::ofstream(path_) << text_;
    return path_;
  }

 private:
  fs::path dir_;
  fs::path path_;
  std::string text_;
};

TEST(ComposeMatchesLaunch, ComposeRunsTheLaunchFileNodesWithTheSameExecutablesFilesAndOverrides) {
  const StackDescription launch = launch_stack();
  const StackDescription compose = ddc::test::read_compose_file(kComposeFile);
  ASSERT_GE(launch.size(), 7u) << "the reader found fewer nodes than sim.launch.yaml has";
  const std::vector<std::string> diff = ddc::test::differences(launch, compose, kContainerOnly);
  EXPECT_TRUE(diff.empty()) << "compose.yaml and sim.launch.yaml disagree:\n" << joined(diff);
  for (const auto& [name, node] : launch) {
    for (const std::string& file : node.param_files) {
      EXPECT_TRUE(fs::is_regular_file(kSourceDir / file)) << name << ": " << file << " does not exist";
    }
  }
}

TEST(ComposeMatchesLaunch, EveryNodeServiceUsesTheOneImageAndTheDiscoveryServer) {
  ComposeExtras extras;
  const StackDescription compose = ddc::test::read_compose_file(kComposeFile, &extras);
  ASSERT_TRUE(extras.discovery_command.has_value()) << "no `discovery` service";
  const std::vector<std::string> server = {"fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811"};
  EXPECT_EQ(*extras.discovery_command, server);
  EXPECT_EQ(extras.image["discovery"], "ddc-drive:latest");
  for (const auto& [name, node] : compose) {
    EXPECT_EQ(extras.image[name], "ddc-drive:latest") << name;
    EXPECT_EQ(node.env.count("ROS_DISCOVERY_SERVER") ? node.env.at("ROS_DISCOVERY_SERVER") : "", kDiscoveryServer)
        << name;
    EXPECT_EQ(extras.depends_on[name], std::vector<std::string>{"discovery"}) << name;
  }
}

TEST(ComposeMatchesLaunch, PlantSimSendsCanFramesToTheAdapterContainerAddress) {
  ComposeExtras extras;
  const StackDescription compose = ddc::test::read_compose_file(kComposeFile, &extras);
  ASSERT_EQ(compose.count("plant_sim"), 1u);
  ASSERT_EQ(compose.count("vehicle_can_adapter"), 1u);
  ASSERT_EQ(extras.ipv4_address.count("vehicle_can_adapter"), 1u) << "the adapter needs a fixed address";
  EXPECT_EQ(compose.at("plant_sim").params.at("udp.remote_host"), extras.ipv4_address["vehicle_can_adapter"]);
  EXPECT_EQ(compose.at("plant_sim").params.at("udp.bind_host"), "0.0.0.0");
  EXPECT_EQ(compose.at("vehicle_can_adapter").params.at("udp.bind_host"), "0.0.0.0");
}

TEST(ComposeMatchesLaunch, RecorderAndTrainerShareTheDatasetsVolumeAtTheRecordedPath) {
  ComposeExtras extras;
  const StackDescription compose = ddc::test::read_compose_file(kComposeFile, &extras);
  const std::string datasets = compose.at("dataset_recorder").params.at("root_dir");
  const std::string models = compose.at("trainer").params.at("model_dir");
  ASSERT_EQ(extras.volumes["dataset_recorder"].count(datasets), 1u) << datasets << " is not a volume";
  ASSERT_EQ(extras.volumes["trainer"].count(datasets), 1u) << "the trainer cannot read " << datasets;
  EXPECT_EQ(extras.volumes["trainer"][datasets], extras.volumes["dataset_recorder"][datasets]);
  EXPECT_EQ(extras.volumes["trainer"].count(models), 1u) << models << " is not a volume";
}

TEST(ComposeMatchesLaunch, ReportsANodeThatOnlyTheLaunchFileHas) {
  EditedCopy launch(kLaunchFile, "sim.launch.yaml");
  launch.append(
      "- node:\n"
      "    exec: extra_node\n"
      "    name: extra_node\n"
      "    param:\n"
      "    - from: \"$(var config)/extra_node.yaml\"\n");
  const auto diff = ddc::test::differences(launch_stack(launch.write()),
                                           ddc::test::read_compose_file(kComposeFile), kContainerOnly);
  EXPECT_TRUE(mentions(diff, "node extra_node is in the launch file but has no compose service")) << joined(diff);
}

TEST(ComposeMatchesLaunch, ReportsANodeThatOnlyComposeHas) {
  EditedCopy launch(kLaunchFile, "sim.launch.yaml");
  launch.replace("- node:\n    exec: trainer\n", "- node:\n    if: \"false\"\n    exec: trainer\n");
  const auto diff = ddc::test::differences(launch_stack(launch.write()),
                                           ddc::test::read_compose_file(kComposeFile), kContainerOnly);
  EXPECT_TRUE(mentions(diff, "node trainer has a compose service but is not in the launch file")) << joined(diff);
}

TEST(ComposeMatchesLaunch, ReportsAnOverrideOrParameterFileThatDiffers) {
  EditedCopy compose(kComposeFile, "compose.yaml");
  compose.replace("      - config/ddc_${DDC_CONFIG:-paper}.yaml\n", "      - config/ddc_best.yaml\n");
  compose.replace("      - muscle_actuator_adapter\n      - --params-file\n      - config/muscle_actuator_adapter.yaml\n"
                  "      - -p\n      - use_sim_time:=true\n",
                  "      - muscle_actuator_adapter\n      - --params-file\n      - config/muscle_actuator_adapter.yaml\n"
                  "      - -p\n      - use_sim_time:=false\n");
  const auto diff = ddc::test::differences(launch_stack(), ddc::test::read_compose_file(compose.write()),
                                           kContainerOnly);
  EXPECT_TRUE(mentions(diff, "controller: parameter files [config/controller.yaml config/ddc_paper.yaml]"))
      << joined(diff);
  EXPECT_TRUE(mentions(diff, "muscle_actuator_adapter: use_sim_time:=true in the launch file, :=false in compose"))
      << joined(diff);
}

TEST(ComposeMatchesLaunch, ReportsAComposeOverrideTheLaunchFileDoesNotHave) {
  EditedCopy compose(kComposeFile, "compose.yaml");
  compose.replace("      - bond_timeout_s:=1.0\n", "      - bond_timeout_s:=1.0\n      - -p\n      - extra:=1\n");
  const auto diff = ddc::test::differences(launch_stack(), ddc::test::read_compose_file(compose.write()),
                                           kContainerOnly);
  EXPECT_TRUE(mentions(diff, "lifecycle_manager: extra:=1 in compose, not in the launch file")) << joined(diff);
}

// --- the secure variant: compose.yaml + compose.secure.yaml against sim_secure.launch.yaml -------

StackDescription secure_launch_stack() {
  return ddc::test::read_launch_file(kSecureLaunchFile, "bringup",
                                     {{"data_dir", kContainerDataDir}, {"security", kContainerKeystore}});
}

TEST(ComposeMatchesLaunch, SecureComposeRunsTheSecureLaunchFileNodesWithTheSameSecurity) {
  const StackDescription launch = secure_launch_stack();
  const StackDescription compose = ddc::test::read_compose_files({kComposeFile, kSecureComposeFile});
  ASSERT_GE(launch.size(), 7u) << "the reader found fewer nodes than sim_secure.launch.yaml includes";
  // The launch file's set_env reaches every node: the same ROS_SECURITY_* in every container.
  for (const auto& [name, node] : launch) {
    EXPECT_EQ(node.env.count("ROS_SECURITY_ENABLE") ? node.env.at("ROS_SECURITY_ENABLE") : "", "true") << name;
    EXPECT_EQ(node.env.count("ROS_SECURITY_KEYSTORE") ? node.env.at("ROS_SECURITY_KEYSTORE") : "", kContainerKeystore)
        << name;
  }
  const std::vector<std::string> diff = ddc::test::differences(launch, compose, kContainerOnly);
  EXPECT_TRUE(diff.empty()) << "compose.yaml + compose.secure.yaml and sim_secure.launch.yaml disagree:\n"
                            << joined(diff);
}

TEST(ComposeMatchesLaunch, SecureComposeMountsOnlyEachNodesOwnEnclaveReadOnly) {
  ComposeExtras extras;
  const StackDescription compose = ddc::test::read_compose_files({kComposeFile, kSecureComposeFile}, &extras);
  for (const auto& [name, node] : compose) {
    const std::string own = kContainerKeystore + "/enclaves/" + name;
    ASSERT_EQ(extras.volumes[name].count(own), 1u) << name << " does not mount its enclave at " << own;
    EXPECT_TRUE(fs::path(extras.volumes[name][own]).lexically_normal().generic_string().ends_with("/enclaves/" + name))
        << name << " mounts " << extras.volumes[name][own] << " as its enclave";
    EXPECT_EQ(extras.read_only[name].count(own), 1u) << name << ": its enclave is not mounted read-only";
    for (const auto& [target, source] : extras.volumes[name]) {
      if (target == own) continue;
      // Nothing else of the keystore: no other enclave, no CA key, not the whole directory.
      EXPECT_EQ(target.rfind(kContainerKeystore, 0), std::string::npos) << name << " also mounts " << target;
      EXPECT_EQ(source.find("enclaves"), std::string::npos) << name << " also mounts " << source;
      EXPECT_EQ(source.find("private"), std::string::npos) << name << " also mounts " << source;
    }
  }
}

TEST(ComposeMatchesLaunch, SecureComposeDiscoversThroughEveryServiceAddressAsAnInitialPeer) {
  // No discovery server and no multicast: docker/fastdds_secure.xml's initial peers must be
  // exactly the node services' fixed addresses, and every node must use that profile.
  ComposeExtras extras;
  const StackDescription compose = ddc::test::read_compose_files({kComposeFile, kSecureComposeFile}, &extras);
  std::set<std::string> addresses;
  for (const auto& [name, node] : compose) {
    ASSERT_EQ(extras.ipv4_address.count(name), 1u) << name << " has no fixed address on the ddc network";
    EXPECT_TRUE(addresses.insert(extras.ipv4_address[name]).second) << name << ": address used twice";
    EXPECT_EQ(node.env.count("ROS_DISCOVERY_SERVER") ? node.env.at("ROS_DISCOVERY_SERVER") : "unset", "") << name;
    EXPECT_EQ(node.env.count("FASTRTPS_DEFAULT_PROFILES_FILE") ? node.env.at("FASTRTPS_DEFAULT_PROFILES_FILE") : "",
              "/opt/ddc/share/ddc/docker/fastdds_secure.xml")
        << name;
  }
  const std::string profile = read_text(kSourceDir / "docker/fastdds_secure.xml");
  const std::size_t begin = profile.find("<initialPeersList>");
  const std::size_t end = profile.find("</initialPeersList>");
  ASSERT_NE(begin, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  std::set<std::string> peers;
  const std::regex address("<address>([0-9.]+)</address>");
  const std::string list = profile.substr(begin, end - begin);
  for (auto it = std::sregex_iterator(list.begin(), list.end(), address); it != std::sregex_iterator(); ++it) {
    peers.insert((*it)[1]);
  }
  EXPECT_EQ(peers, addresses) << "docker/fastdds_secure.xml's initial peers are not the services' addresses";
  EXPECT_NE(read_text(kSourceDir / "docker/Dockerfile").find("docker/fastdds_secure.xml"), std::string::npos)
      << "the image does not contain the profile";
}

TEST(ComposeMatchesLaunch, SecureComposeReportsASecurityVariableThatDiffers) {
  // The comparison covers the security environment: a wrong keystore path is reported.
  EditedCopy secure(kSecureComposeFile, "compose.secure.yaml");
  secure.replace("  ROS_SECURITY_KEYSTORE: /var/lib/ddc/keys\n", "  ROS_SECURITY_KEYSTORE: /keys\n");
  const auto diff = ddc::test::differences(secure_launch_stack(),
                                           ddc::test::read_compose_files({kComposeFile, secure.write()}),
                                           kContainerOnly);
  EXPECT_TRUE(mentions(diff, "controller: ROS_SECURITY_KEYSTORE=/var/lib/ddc/keys in the launch file, /keys in compose"))
      << joined(diff);
}

}  // namespace
