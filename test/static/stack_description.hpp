#pragma once
// The stack as bringup/sim.launch.yaml and docker/compose.yaml each describe it, read into one
// plain shape so that the two can be compared (also sim_secure.launch.yaml against compose.yaml
// with the docker/compose.secure.yaml override): which nodes, run by which executable, with which
// parameter files and name:=value overrides. Two small readers, not the launcher: the launch
// reader resolves $(var), $(dirname) and $(env NAME DEFAULT) (the default, so the result does not
// depend on the caller's environment); the compose reader resolves ${NAME:-default} the same way.
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ddc::test {

/// One node of the stack.
struct NodeDescription {
  std::string exec;                              ///< executable name
  std::vector<std::string> param_files;          ///< in order, relative to the project root
  std::map<std::string, std::string> params;     ///< name → canonical value ("true", "[a, b]")
  bool respawn = false;                          ///< launch respawn / compose restart policy
  std::map<std::string, std::string> env;        ///< environment the node gets (ROS_DOMAIN_ID, …)
};

/// By node name.
using StackDescription = std::map<std::string, NodeDescription>;

/// Reads the node entries of a ROS 2 YAML launch file. @p dirname is what $(dirname) stands for,
/// relative to the project root ("bringup"), so parameter-file paths come out relative to it.
/// @p args overrides argument defaults. @throws std::runtime_error on an entry or substitution
/// this reader does not know (rather than skipping it and comparing less than the file says).
StackDescription read_launch_file(const std::filesystem::path& file, const std::string& dirname,
                                  const std::map<std::string, std::string>& args);

/// What compose.yaml says beyond the nodes: the discovery service and the container plumbing.
struct ComposeExtras {
  std::optional<std::vector<std::string>> discovery_command;  ///< the `discovery` service's command
  std::map<std::string, std::vector<std::string>> depends_on;        ///< service → services
  std::map<std::string, std::string> ipv4_address;                   ///< service → fixed address
  std::map<std::string, std::map<std::string, std::string>> volumes;  ///< service → target → volume
  std::map<std::string, std::set<std::string>> read_only;            ///< service → targets mounted :ro
  std::map<std::string, std::string> image;                          ///< service → image
};

/// Reads the services of a compose file; every service but `discovery` is a node whose
/// `command:` is `<exec> [--name N] [--params-file F]... [-p name:=value]...`.
StackDescription read_compose_file(const std::filesystem::path& file, ComposeExtras* extras = nullptr);

/// The services of @p files merged in order, as `docker compose -f a -f b` merges an override
/// file into the base (environment by variable, volumes by container path, other keys replaced);
/// every service of an override must be in the first file. @throws std::runtime_error.
StackDescription read_compose_files(const std::vector<std::filesystem::path>& files, ComposeExtras* extras = nullptr);

/// Overrides only the containers have, because they run on a bridge network (CAN over UDP
/// between two containers); every other compose override must be one of the launch file.
using ContainerOnlyParams = std::map<std::string, std::set<std::string>>;

/// Every way @p compose differs from @p launch, one sentence each; empty when they agree.
std::vector<std::string> differences(const StackDescription& launch, const StackDescription& compose,
                                     const ContainerOnlyParams& container_only);

}  // namespace ddc::test
