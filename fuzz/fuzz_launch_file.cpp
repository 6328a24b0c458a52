// Bytes → a launch file (bringup/*.launch.yaml) parsed and validated by ddc_launch's parser,
// with a fixed environment, a resolver that knows two executables, a container that lists
// two plugins, and a parameter file, a second launch file and one that includes itself beside
// it to `from:` / include.
// Properties: no crash, no sanitizer report, only LaunchError (also for an include cycle or a
// deep nesting: an error, never a stack overflow).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ddc/launch/description.hpp"
#include "ddc/launch/parser.hpp"
#include "fuzz_support.hpp"

namespace {

const ddc::launch::ParseOptions& options() {
  static const ddc::launch::ParseOptions o = [] {
    const ddc::fuzz::ScratchDir& dir = ddc::fuzz::scratch();
    dir.write("params.yaml", "/**:\n  ros__parameters:\n    use_sim_time: true\n");
    dir.write("other.launch.yaml",
              "launch:\n- arg: {name: rate, default: '5'}\n- node: {exec: fake_node, name: other, "
              "param: [{name: rate_hz, value: $(var rate)}]}\n");
    // Includes itself: an include cycle the input can reach (an error, not a stack overflow).
    dir.write("cycle.launch.yaml", "launch:\n- include: {file: $(dirname)/cycle.launch.yaml}\n");
    ddc::launch::ParseOptions p;
    // Both "executables" are this fuzzer itself: any existing executable file will do.
    p.resolver = ddc::launch::ExecResolver({{"fake_node", "/proc/self/exe"}, {"ddc_container", "/proc/self/exe"}},
                                           "", "");
    p.list_plugins = [](const std::string&) { return std::vector<std::string>{"demo::Talker", "demo::Listener"}; };
    p.environment = {{"HOME", "/home/fuzz"}, {"ROS_DOMAIN_ID", "3"}};
    return p;
  }();
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const ddc::launch::ParseOptions& o = options();
  // From memory, as if it were main.launch.yaml in the scratch directory (for its includes):
  // parse_launch_file() reads the file and hands its text to this same function.
  static const std::string path = ddc::fuzz::scratch().path() + "/main.launch.yaml";
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)ddc::launch::parse_launch_text(text, path, o);
  } catch (const ddc::launch::LaunchError&) {
  }
  return 0;
}
