// ROS 2 parameter files and --ros-args parameter arguments.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "ddc/core/parameter_file.hpp"

namespace ddc::core {
namespace {

constexpr std::string_view kNode = "controller";

/// A private directory under the system temp dir, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ddc_core_test_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  /// Writes @p text to @p name in the directory and returns its path.
  std::string write(const std::string& name, std::string_view text) const {
    const std::string file = (path_ / name).string();
    std::ofstream(file) << text;
    return file;
  }

 private:
  std::filesystem::path path_;
};

std::string file_error(const std::string& path) {
  try {
    load_parameter_file(path, kNode);
  } catch (const ParameterFileError& e) {
    return e.what();
  }
  return "(no ParameterFileError)";
}

std::string value_error(std::string_view text) {
  try {
    parse_yaml_value(text);
  } catch (const ParameterFileError& e) {
    return e.what();
  }
  return "(no ParameterFileError)";
}

const ParameterOverride& find(const std::vector<ParameterOverride>& overrides, const std::string& name) {
  for (const auto& o : overrides) {
    if (o.parameter.name == name) return o;
  }
  throw std::runtime_error("no override for " + name);
}

ParameterDescriptor typed(std::string name, ParameterType type) {
  ParameterDescriptor d;
  d.name = std::move(name);
  d.type = type;
  return d;
}

/// argv from string literals.
struct Args {
  explicit Args(std::vector<std::string> a) : storage(std::move(a)) {
    for (const auto& s : storage) pointers.push_back(s.c_str());
  }
  int argc() const { return static_cast<int>(pointers.size()); }
  const char* const* argv() const { return pointers.data(); }
  std::vector<std::string> storage;
  std::vector<const char*> pointers;
};

// --- values -----------------------------------------------------------------------------

TEST(ParseYamlValue, TypesScalarsLikeRos2) {
  EXPECT_EQ(parse_yaml_value("true"), ParameterValue(true));
  EXPECT_EQ(parse_yaml_value("False"), ParameterValue(false));
  EXPECT_EQ(parse_yaml_value("on"), ParameterValue(true));
  EXPECT_EQ(parse_yaml_value("42"), ParameterValue(std::int64_t{42}));
  EXPECT_EQ(parse_yaml_value("-3"), ParameterValue(std::int64_t{-3}));
  EXPECT_EQ(parse_yaml_value("+7"), ParameterValue(std::int64_t{7}));
  EXPECT_EQ(parse_yaml_value("0.5"), ParameterValue(0.5));
  EXPECT_EQ(parse_yaml_value("1e3"), ParameterValue(1000.0));
  EXPECT_EQ(parse_yaml_value("1.0"), ParameterValue(1.0));
  EXPECT_EQ(parse_yaml_value("-.inf"), ParameterValue(-std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(std::isnan(std::get<double>(parse_yaml_value(".nan"))));
  EXPECT_EQ(parse_yaml_value("abc"), ParameterValue(std::string("abc")));
  EXPECT_EQ(parse_yaml_value("http://x:8080"), ParameterValue(std::string("http://x:8080")));
  EXPECT_EQ(parse_yaml_value("'42'"), ParameterValue(std::string("42")));
  EXPECT_EQ(parse_yaml_value("\"true\""), ParameterValue(std::string("true")));
  EXPECT_EQ(parse_yaml_value("!!str 3"), ParameterValue(std::string("3")));
  EXPECT_EQ(parse_yaml_value("99999999999999999999"), ParameterValue(1e20));  // too big for int64
}

TEST(ParseYamlValue, TypesHomogeneousArrays) {
  EXPECT_EQ(parse_yaml_value("[1, 2]"), ParameterValue(std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(parse_yaml_value("[0.5, 1.5]"), ParameterValue(std::vector<double>{0.5, 1.5}));
  EXPECT_EQ(parse_yaml_value("[true, false]"), ParameterValue(std::vector<bool>{true, false}));
  EXPECT_EQ(parse_yaml_value("[a, 'b']"), ParameterValue(std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(parse_yaml_value("[]"), ParameterValue(std::vector<std::string>{}));
}

TEST(ParseYamlValue, RejectsMixedNestedNullAndMapValues) {
  EXPECT_EQ(value_error("[1, 2.5]"),
            "\"[1, 2.5]\": mixed-type array: element 0 is integer, element 1 is double '2.5'");
  EXPECT_EQ(value_error("[1, abc]"),
            "\"[1, abc]\": mixed-type array: element 0 is integer, element 1 is string 'abc'");
  EXPECT_EQ(value_error("[[1]]"), "\"[[1]]\": array element 0 is not a scalar (arrays must be flat)");
  EXPECT_EQ(value_error(""), "\"\": null value: give the parameter a value");
  EXPECT_EQ(value_error("~"), "\"~\": null value: give the parameter a value");
  EXPECT_EQ(value_error("{a: 1}"), "\"{a: 1}\": a map is not a parameter value");
  EXPECT_NE(value_error("[1, 2"), "(no ParameterFileError)");
}

TEST(ParseYamlValue, ReadsBackWhatToStringWrites) {
  const std::vector<ParameterValue> kValues = {true,
                                               std::int64_t{-12},
                                               0.1,
                                               1.0,
                                               1e-300,
                                               std::vector<double>{1.0, 0.25},
                                               std::vector<std::int64_t>{3, 4},
                                               std::vector<std::string>{"a b", "c"}};
  for (const auto& value : kValues) EXPECT_EQ(parse_yaml_value(to_string(value)), value) << to_string(value);
}

// --- files ------------------------------------------------------------------------------

TEST(ParameterFile, NodeKeyWinsOverWildcardWhateverTheOrderInTheFile) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 2.0\n"
                                     "/**:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 1.0\n"
                                     "    use_sim_time: true\n");
  const auto overrides = load_parameter_file(path, kNode);
  ASSERT_EQ(overrides.size(), 3U);
  // Wildcard entries come first so that the store's last-wins rule prefers the node's own.
  EXPECT_EQ(overrides[0].source, path + ":6");
  EXPECT_EQ(overrides[2].parameter.name, "kp");
  EXPECT_EQ(overrides[2].source, path + ":3");

  ParameterStore store(std::string{kNode});
  store.set_overrides(overrides);
  EXPECT_EQ(store.declare(typed("kp", ParameterType::Double), 0.1), ParameterValue(2.0));
  EXPECT_EQ(store.declare(typed("use_sim_time", ParameterType::Bool), false), ParameterValue(true));
}

TEST(ParameterFile, LeadingSlashNodeKeyMatchesAndOtherNodesAreIgnored) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "/controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 2.0\n"
                                     "plant_sim:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 9.0\n"
                                     "    seed: 4\n");
  const auto overrides = load_parameter_file(path, "/controller");
  ASSERT_EQ(overrides.size(), 1U);
  EXPECT_EQ(overrides[0].parameter.value, ParameterValue(2.0));
  EXPECT_EQ(load_parameter_file(path, "plant_sim").size(), 2U);
  EXPECT_TRUE(load_parameter_file(path, "trainer").empty());
}

TEST(ParameterFile, NestedKeysFlattenWithDotsAndKeepTheirLines) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    pid:\n"
                                     "      kp: 0.5\n"
                                     "      limits:\n"
                                     "        max_deg: 50\n"
                                     "    muscles: [soleus, gastrocnemius]\n"
                                     "    gains:\n"
                                     "      - 1.5\n"
                                     "      - 2.5\n");
  const auto overrides = load_parameter_file(path, kNode);
  ASSERT_EQ(overrides.size(), 4U);
  EXPECT_EQ(find(overrides, "pid.kp").parameter.value, ParameterValue(0.5));
  EXPECT_EQ(find(overrides, "pid.kp").source, path + ":4");
  EXPECT_EQ(find(overrides, "pid.limits.max_deg").parameter.value, ParameterValue(std::int64_t{50}));
  EXPECT_EQ(find(overrides, "pid.limits.max_deg").source, path + ":6");
  EXPECT_EQ(find(overrides, "muscles").parameter.value,
            ParameterValue(std::vector<std::string>{"soleus", "gastrocnemius"}));
  EXPECT_EQ(find(overrides, "gains").parameter.value, ParameterValue(std::vector<double>{1.5, 2.5}));
  EXPECT_EQ(find(overrides, "gains").source, path + ":8");
}

TEST(ParameterFile, EmptyFileHasNoParameters) {
  const TempDir dir;
  EXPECT_TRUE(load_parameter_file(dir.write("p.yaml", "# nothing yet\n"), kNode).empty());
}

TEST(ParameterFile, MalformedYamlIsRejectedWithFileLineAndColumn) {
  const TempDir dir;
  const std::string path = dir.write("bad.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: [1, 2\n"
                                     "    ki: 3\n");
  const std::string error = file_error(path);
  EXPECT_EQ(error.rfind(path + ":", 0), 0U) << error;
  // yaml-cpp reports the unterminated flow sequence where it gives up (line 4 or later).
  EXPECT_NE(error.find(path + ":4:"), std::string::npos) << error;
}

TEST(ParameterFile, BadIndentationIsRejectedWithFileAndLine) {
  const TempDir dir;
  const std::string path = dir.write("bad.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 1\n"
                                     "   ki: 3\n");
  EXPECT_EQ(file_error(path).rfind(path + ":4:", 0), 0U) << file_error(path);
}

TEST(ParameterFile, MissingRosParametersIsRejectedWithFileAndLine) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "/**:\n"
                                     "  ros__parameters:\n"
                                     "    a: 1\n"
                                     "controller:\n"
                                     "  kp: 0.5\n");
  EXPECT_EQ(file_error(path), path + ":4:1: 'controller' has no ros__parameters");
}

TEST(ParameterFile, KeyBesideRosParametersIsRejected) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 0.5\n"
                                     "  ros_parameters:\n"
                                     "    ki: 0.5\n");
  EXPECT_EQ(file_error(path),
            path + ":4:3: 'controller': unexpected key 'ros_parameters' beside ros__parameters");
}

TEST(ParameterFile, MistakeInAnotherNodesSectionIsStillReported) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "plant_sim:\n"
                                     "  ros__parameters:\n"
                                     "    seeds: [1, x]\n");
  EXPECT_EQ(file_error(path),
            path + ":3:16: seeds: mixed-type array: element 0 is integer, element 1 is string 'x'");
}

TEST(ParameterFile, NullValueIsRejectedWithFileAndLine) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 0.5\n"
                                     "    ki:\n");
  EXPECT_EQ(file_error(path), path + ":4:5: ki: null value: give the parameter a value");
}

TEST(ParameterFile, TopLevelThatIsNotAMapIsRejected) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml", "- controller\n");
  EXPECT_EQ(file_error(path), path + ":1:1: expected a map from node names (or /**) to ros__parameters");
}

TEST(ParameterFile, TextInMemoryReadsAsTheSameFileDoes) {
  // load_parameter_file() reads the file and parses its text with parse_parameter_text() (the
  // entry point the fuzzer drives): the same overrides, sources and errors.
  const std::string text =
      "/**:\n"
      "  ros__parameters:\n"
      "    use_sim_time: true\n"
      "controller:\n"
      "  ros__parameters:\n"
      "    pid: {kp: 0.5}\n";
  const TempDir dir;
  const std::string path = dir.write("p.yaml", text);
  const auto from_file = load_parameter_file(path, kNode);
  const auto from_text = parse_parameter_text(text, path, kNode);
  ASSERT_EQ(from_text.size(), 2U);
  ASSERT_EQ(from_file.size(), from_text.size());
  for (std::size_t i = 0; i < from_text.size(); ++i) {
    EXPECT_EQ(from_text[i].parameter.name, from_file[i].parameter.name);
    EXPECT_EQ(from_text[i].parameter.value, from_file[i].parameter.value);
    EXPECT_EQ(from_text[i].source, from_file[i].source);
  }
  EXPECT_EQ(find(from_text, "pid.kp").source, path + ":6");
  const std::string bad = "controller:\n  ros__parameters:\n    kp: 1\n   ki: 3\n";
  std::string error = "(no ParameterFileError)";
  try {
    parse_parameter_text(bad, "in-memory.yaml", kNode);
  } catch (const ParameterFileError& e) {
    error = e.what();
  }
  EXPECT_EQ(error.rfind("in-memory.yaml:4:", 0), 0U) << error;
  const std::string bad_path = dir.write("bad.yaml", bad);
  EXPECT_EQ(error.substr(std::string("in-memory.yaml").size()), file_error(bad_path).substr(bad_path.size()));
}

TEST(ParameterFile, MissingFileIsRejectedNamingIt) {
  EXPECT_EQ(file_error("/nonexistent/ddc/p.yaml"), "/nonexistent/ddc/p.yaml: cannot open parameter file");
}

TEST(ParameterFile, DirectoryIsRejectedNamingIt) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml", "");
  const std::string directory = std::filesystem::path(path).parent_path().string();
  EXPECT_EQ(file_error(directory).rfind(directory + ": cannot read parameter file", 0), 0U)
      << file_error(directory);
}

TEST(ParameterFile, WrongTypeForADeclaredParameterIsRejectedAtDeclareNamingFileAndLine) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    pid:\n"
                                     "      kp: abc\n");
  ParameterStore store(std::string{kNode});
  store.set_overrides(load_parameter_file(path, kNode));
  try {
    store.declare(typed("pid.kp", ParameterType::Double), 0.5);
    FAIL() << "declare accepted a string for a double";
  } catch (const ParameterError& e) {
    EXPECT_EQ(std::string(e.what()), "pid.kp: expected double, got string \"abc\" (" + path + ":4)");
  }
  EXPECT_FALSE(store.has("pid.kp"));
}

TEST(ParameterFile, OutOfRangeValueIsRejectedAtDeclareNamingFileAndLine) {
  const TempDir dir;
  const std::string path = dir.write("controller.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    controller:\n"
                                     "      alpha: -3\n");
  ParameterStore store(std::string{kNode});
  store.set_overrides(load_parameter_file(path, kNode));
  ParameterDescriptor alpha = typed("controller.alpha", ParameterType::Integer);
  alpha.integer_range = IntegerRange{0, 1000};
  try {
    store.declare(alpha, std::int64_t{30});
    FAIL() << "declare accepted an out-of-range value";
  } catch (const ParameterError& e) {
    EXPECT_EQ(std::string(e.what()), "controller.alpha = -3: must be in [0, 1000] (" + path + ":4)");
  }
}

// --- command line -----------------------------------------------------------------------

TEST(ParameterArgs, CommandLineWinsOverTheFileWhereverItAppears) {
  const TempDir dir;
  const std::string path = dir.write("p.yaml",
                                     "controller:\n"
                                     "  ros__parameters:\n"
                                     "    kp: 2.0\n"
                                     "    ki: 0.5\n");
  const Args args(
      {"controller", "--ros-args", "-p", "kp:=3.5", "--params-file", path, "--param", "mode:=pid2"});
  const ParsedArguments parsed = parse_parameter_args(args.argc(), args.argv(), kNode);
  ASSERT_EQ(parsed.overrides.size(), 4U);
  EXPECT_EQ(parsed.overrides[3].parameter.name, "mode");
  EXPECT_EQ(parsed.overrides[3].source, "--param");
  EXPECT_EQ(parsed.remaining, std::vector<std::string>{"controller"});

  ParameterStore store(std::string{kNode});
  store.set_overrides(parsed.overrides);
  EXPECT_EQ(store.declare(typed("kp", ParameterType::Double), 0.1), ParameterValue(3.5));
  EXPECT_EQ(store.declare(typed("ki", ParameterType::Double), 0.1), ParameterValue(0.5));
  EXPECT_EQ(store.declare(typed("mode", ParameterType::String), std::string("pid1")),
            ParameterValue(std::string("pid2")));
}

TEST(ParameterArgs, OtherArgumentsAndRosArgsMarkersAreSeparated) {
  const Args args(
      {"ddc_node", "--verbose", "--ros-args", "-p", "x:=1", "--", "input.csv", "--", "-p", "y:=2"});
  const ParsedArguments parsed = parse_parameter_args(args.argc(), args.argv(), kNode);
  EXPECT_EQ(parsed.remaining, (std::vector<std::string>{"ddc_node", "--verbose", "input.csv", "--"}));
  ASSERT_EQ(parsed.overrides.size(), 2U);
  EXPECT_EQ(parsed.overrides[0].parameter.value, ParameterValue(std::int64_t{1}));
  EXPECT_EQ(parsed.overrides[1].parameter.name, "y");
}

TEST(ParameterArgs, NodeScopedAssignmentAppliesOnlyToThatNode) {
  const Args args(
      {"n", "-p", "plant_sim:seed:=4", "-p", "/controller:kp:=1.5", "-p", "controller:ki:=[1, 2]"});
  const ParsedArguments parsed = parse_parameter_args(args.argc(), args.argv(), kNode);
  ASSERT_EQ(parsed.overrides.size(), 2U);
  EXPECT_EQ(parsed.overrides[0].parameter.name, "kp");
  EXPECT_EQ(parsed.overrides[0].parameter.value, ParameterValue(1.5));
  EXPECT_EQ(parsed.overrides[1].parameter.value, ParameterValue(std::vector<std::int64_t>{1, 2}));
}

TEST(ParameterArgs, MalformedArgumentsAreRejectedNamingThem) {
  const auto error = [](std::vector<std::string> a) -> std::string {
    const Args args(std::move(a));
    try {
      parse_parameter_args(args.argc(), args.argv(), kNode);
    } catch (const ParameterFileError& e) {
      return e.what();
    }
    return "(no ParameterFileError)";
  };
  EXPECT_EQ(error({"n", "-p", "kp=3"}), "--param \"kp=3\": expected name:=value");
  EXPECT_EQ(error({"n", "--param"}), "--param: missing argument");
  EXPECT_EQ(error({"n", "--params-file"}), "--params-file: missing argument");
  EXPECT_EQ(error({"n", "-p", "controller::=3"}), "--param \"controller::=3\": empty parameter name");
  EXPECT_EQ(
      error({"n", "-p", "kp:=[1, x]"}),
      "--param kp:=[1, x]: \"[1, x]\": mixed-type array: element 0 is integer, element 1 is string 'x'");
  EXPECT_EQ(error({"n", "-p", "kp:="}), "--param kp:=: \"\": null value: give the parameter a value");
  EXPECT_EQ(error({"n", "--params-file", "/nonexistent/p.yaml"}),
            "/nonexistent/p.yaml: cannot open parameter file");
}

}  // namespace
}  // namespace ddc::core
