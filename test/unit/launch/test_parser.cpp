#include "ddc/launch/parser.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include "launch_test_util.hpp"

namespace ddc::launch {
namespace {

using test::TempDir;

class Parser : public ::testing::Test {
 protected:
  Parser() {
    node_ = dir_.executable("bin/fake_node");
    dir_.executable("bin/lifecycle_manager");
    container_ = dir_.executable("bin/ddc_container");
    dir_.executable("bin/server");
    params_ = dir_.write("params.yaml", "/**:\n  ros__parameters:\n    x: 1\n");
    options_.resolver = ExecResolver({{"fake_node", node_}, {"ddc_container", container_}}, dir_.path() + "/bin", "");
    options_.list_plugins = [this](const std::string& path) {
      ++plugin_queries_;
      EXPECT_EQ(path, container_);
      return std::vector<std::string>{"demo::Talker", "demo::Listener"};
    };
    options_.environment = {{"HOME", "/home/test"}, {"ROS_DOMAIN_ID", "3"}};
  }

  std::string file(const std::string& name = "main.launch.yaml") const { return dir_.path() + "/" + name; }

  LaunchDescription parse(const std::string& text, std::vector<std::pair<std::string, std::string>> args = {}) {
    options_.arguments = std::move(args);
    return parse_launch_file(dir_.write("main.launch.yaml", text), options_);
  }

  /// The error message of parsing @p text ("(no error)" when it parses).
  std::string error_of(const std::string& text, std::vector<std::pair<std::string, std::string>> args = {}) {
    try {
      parse(text, std::move(args));
    } catch (const LaunchError& e) {
      return e.what();
    }
    return "(no error)";
  }

  static const Process& process(const LaunchDescription& d, const std::string& label) {
    const auto it = std::find_if(d.processes.begin(), d.processes.end(), [&](const Process& p) { return p.label == label; });
    if (it == d.processes.end()) throw std::runtime_error("no process " + label);
    return *it;
  }

  TempDir dir_;
  std::string node_;
  std::string container_;
  std::string params_;
  ParseOptions options_;
  int plugin_queries_ = 0;
};

// --- elements -------------------------------------------------------------------------------

TEST_F(Parser, NodeWithEveryKeyBecomesItsCommandLine) {
  const auto d = parse(R"Y(launch:
- node:
    pkg: ignored_pkg
    exec: fake_node
    name: talker
    namespace: robot
    param:
    - from: )Y" + params_ + R"Y(
    - name: rate_hz
      value: 5.0
    - name: names
      value: [a, b]
    env:
    - name: EXTRA
      value: "1"
    args: "--activate -p extra:=2"
    respawn: "true"
    respawn_delay: "0.5"
    output: both
)Y");
  ASSERT_EQ(d.processes.size(), 1u);
  const Process& p = d.processes[0];
  EXPECT_EQ(p.kind, ProcessKind::Node);
  EXPECT_EQ(p.label, "robot/talker");
  EXPECT_EQ(p.full_node_name, "robot/talker");
  EXPECT_EQ(p.argv, (std::vector<std::string>{node_, "--name", "robot/talker", "--params-file", params_, "-p",
                                              "rate_hz:=5.0", "-p", "names:=[a, b]", "--activate", "-p", "extra:=2"}));
  EXPECT_EQ(p.environment.at("EXTRA"), "1");
  EXPECT_EQ(p.environment.at("HOME"), "/home/test");
  EXPECT_EQ(p.environment_changes, (std::map<std::string, std::string>{{"EXTRA", "1"}}));
  EXPECT_TRUE(p.respawn);
  EXPECT_DOUBLE_EQ(p.respawn_delay_s, 0.5);
  EXPECT_EQ(p.output, Output::Both);
  EXPECT_TRUE(p.lifecycle_driven);
  EXPECT_EQ(p.where.line, 3);
}

TEST_F(Parser, NodeDefaultsAreRos2s) {
  const auto d = parse("launch:\n- node:\n    exec: fake_node\n");
  const Process& p = d.processes.at(0);
  EXPECT_EQ(p.label, "fake_node");
  EXPECT_EQ(p.argv, std::vector<std::string>{node_});
  EXPECT_FALSE(p.respawn);
  EXPECT_EQ(p.output, Output::Log);
}

TEST_F(Parser, ArgDefaultIsUsedAndCommandLineOverridesIt) {
  const std::string text = R"Y(launch:
- arg: {name: rate, default: "2.0", description: "the rate"}
- node: {exec: fake_node, name: a, param: [{name: rate_hz, value: "$(var rate)"}]}
)Y";
  EXPECT_EQ(parse(text).processes[0].argv.back(), "rate_hz:=2.0");
  const auto d = parse(text, {{"rate", "7"}});
  EXPECT_EQ(d.processes[0].argv.back(), "rate_hz:=7");
  ASSERT_EQ(d.arguments.size(), 1u);
  EXPECT_EQ(d.arguments[0].value, "7");
  EXPECT_EQ(d.arguments[0].description, "the rate");
}

TEST_F(Parser, LetDefinesAVariable) {
  const auto d = parse(R"Y(launch:
- let: {name: config, value: "$(dirname)/cfg"}
- node: {exec: fake_node, name: a, param: [{name: p, value: "$(var config)"}]}
)Y");
  EXPECT_EQ(d.processes[0].argv.back(), "p:=" + dir_.path() + "/cfg");
}

TEST_F(Parser, SetEnvAppliesToTheProcessesAfterIt) {
  const auto d = parse(R"Y(launch:
- node: {exec: fake_node, name: before}
- set_env: {name: ROS_DOMAIN_ID, value: "42"}
- node: {exec: fake_node, name: after}
- node: {exec: fake_node, name: home, param: [{name: h, value: "$(env HOME)"}]}
)Y");
  EXPECT_EQ(process(d, "before").environment.at("ROS_DOMAIN_ID"), "3");
  EXPECT_EQ(process(d, "after").environment.at("ROS_DOMAIN_ID"), "42");
  EXPECT_EQ(process(d, "after").environment_changes.at("ROS_DOMAIN_ID"), "42");
  EXPECT_EQ(process(d, "home").argv.back(), "h:=/home/test");
}

TEST_F(Parser, SetEnvIsSeenByLaterEnvSubstitutions) {
  const auto d = parse(R"Y(launch:
- set_env: {name: MY_VAR, value: "v1"}
- node: {exec: fake_node, name: a, param: [{name: p, value: "$(env MY_VAR)"}]}
)Y");
  EXPECT_EQ(d.processes[0].argv.back(), "p:=v1");
}

TEST_F(Parser, ExecutableSplitsItsCommand) {
  const auto d = parse(R"Y(launch:
- executable:
    cmd: "server -i 0 -l 127.0.0.1 -p 11811"
    name: discovery_server
    output: screen
    env: [{name: A, value: b}]
)Y");
  const Process& p = d.processes.at(0);
  EXPECT_EQ(p.kind, ProcessKind::Executable);
  EXPECT_EQ(p.label, "discovery_server");
  EXPECT_EQ(p.argv, (std::vector<std::string>{dir_.path() + "/bin/server", "-i", "0", "-l", "127.0.0.1", "-p", "11811"}));
  EXPECT_EQ(p.environment.at("A"), "b");
}

TEST_F(Parser, LifecycleManagerOnlyGetsSigterm) {
  const auto d = parse(R"Y(launch:
- node: {exec: lifecycle_manager, name: lifecycle_manager}
- node: {exec: fake_node, name: manager, param: [{name: node_names, value: [a, b]}]}
- node: {exec: fake_node, name: plain}
)Y");
  EXPECT_FALSE(process(d, "lifecycle_manager").lifecycle_driven);
  EXPECT_FALSE(process(d, "manager").lifecycle_driven);
  EXPECT_TRUE(process(d, "plain").lifecycle_driven);
}

TEST_F(Parser, ContainerLoadsItsComposableNodes) {
  const auto d = parse(R"Y(launch:
- push-ros-namespace: {namespace: stack}
- node_container:
    pkg: ddc
    exec: ddc_container
    name: box
    composable_node:
    - plugin: demo::Talker
      name: talker
      param: [{from: )Y" + params_ + R"Y(}, {name: rate_hz, value: "3.0"}]
    - {pkg: ddc, plugin: demo::Listener, name: listener, namespace: sub}
)Y");
  const Process& p = d.processes.at(0);
  EXPECT_EQ(p.kind, ProcessKind::Container);
  EXPECT_EQ(p.label, "stack/box");
  EXPECT_EQ(p.argv, (std::vector<std::string>{container_, "--name", "stack/box"}));
  ASSERT_EQ(p.composable_nodes.size(), 2u);
  EXPECT_EQ(p.composable_nodes[0].full_name, "stack/talker");
  EXPECT_EQ(p.composable_nodes[0].parameters.files, std::vector<std::string>{params_});
  EXPECT_EQ(p.composable_nodes[0].parameters.values.at(0).value, "3.0");
  EXPECT_EQ(p.composable_nodes[1].full_name, "stack/sub/listener");
  EXPECT_EQ(p.composable_nodes[1].node_namespace, "stack/sub");
  EXPECT_EQ(plugin_queries_, 1);
}

// --- conditions -----------------------------------------------------------------------------

TEST_F(Parser, IfAndUnlessSelectEntities) {
  const auto d = parse(R"Y(launch:
- arg: {name: sim, default: "true"}
- node: {exec: fake_node, name: a, if: "$(var sim)"}
- node: {exec: fake_node, name: b, unless: "$(var sim)"}
- node: {exec: fake_node, name: c, if: "0"}
- node: {exec: fake_node, name: d, unless: "False"}
- group: {if: "false", children: [{node: {exec: fake_node, name: e}}]}
)Y");
  ASSERT_EQ(d.processes.size(), 2u);
  EXPECT_EQ(d.processes[0].label, "a");
  EXPECT_EQ(d.processes[1].label, "d");
}

TEST_F(Parser, BadBooleanInIfIsNamedWithItsLine) {
  const std::string e = error_of("launch:\n- arg: {name: x, default: maybe}\n- node: {exec: fake_node, if: \"$(var x)\"}\n");
  EXPECT_NE(e.find("main.launch.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("if: 'maybe' is not a boolean"), std::string::npos) << e;
}

// --- scoping --------------------------------------------------------------------------------

TEST_F(Parser, ScopedGroupKeepsItsChangesInside) {
  const auto d = parse(R"Y(launch:
- let: {name: v, value: outer}
- group:
    scoped: "true"
    children:
    - let: {name: v, value: inner}
    - set_env: {name: G, value: "1"}
    - push-ros-namespace: {namespace: ns}
    - node: {exec: fake_node, name: in, param: [{name: v, value: "$(var v)"}]}
- node: {exec: fake_node, name: out, param: [{name: v, value: "$(var v)"}]}
)Y");
  EXPECT_EQ(process(d, "ns/in").argv.back(), "v:=inner");
  EXPECT_EQ(process(d, "ns/in").environment.at("G"), "1");
  EXPECT_EQ(process(d, "out").argv.back(), "v:=outer");
  EXPECT_EQ(process(d, "out").environment.count("G"), 0u);
}

TEST_F(Parser, UnscopedGroupChangesTheEnclosingScope) {
  const auto d = parse(R"Y(launch:
- group: {scoped: "false", children: [{let: {name: v, value: inner}}]}
- node: {exec: fake_node, name: out, param: [{name: v, value: "$(var v)"}]}
)Y");
  EXPECT_EQ(d.processes[0].argv.back(), "v:=inner");
}

TEST_F(Parser, GroupAsAListTakesBothNamespaceSpellings) {
  const auto d = parse(R"Y(launch:
- group:
  - push_ros_namespace: {namespace: one}
  - node: {exec: fake_node, name: a}
  - group:
    - push-ros-namespace: {namespace: two}
    - node: {exec: fake_node, name: b}
    - node: {exec: fake_node, name: c, namespace: /abs}
- node: {exec: fake_node, name: d}
)Y");
  EXPECT_EQ(d.processes[0].label, "one/a");
  EXPECT_EQ(d.processes[1].label, "one/two/b");
  EXPECT_EQ(d.processes[2].label, "abs/c");
  EXPECT_EQ(d.processes[3].label, "d");
}

TEST_F(Parser, IncludePassesArgsAndKeepsItsScope) {
  dir_.write("sub/child.launch.yaml", R"Y(launch:
- arg: {name: who, default: nobody}
- arg: {name: outer_seen, default: "no"}
- let: {name: leaked, value: "yes"}
- node: {exec: fake_node, name: "$(var who)", param: [{name: d, value: "$(dirname)"}, {name: o, value: "$(var outer_seen)"}]}
)Y");
  const auto d = parse(R"Y(launch:
- arg: {name: outer_seen, default: "inherited"}
- include:
    file: "$(dirname)/sub/child.launch.yaml"
    arg: [{name: who, value: alice}]
- node: {exec: fake_node, name: after, unless: "$(env NOT_SET_X false)"}
- let: {name: probe, value: "x"}
)Y", {{"who", "cli"}});
  const Process& alice = process(d, "alice");
  EXPECT_EQ(alice.argv[alice.argv.size() - 3], "d:=" + dir_.path() + "/sub");
  EXPECT_EQ(alice.argv.back(), "o:=inherited");
  // `who` is declared by the included file, so it is a valid command-line argument; the include's
  // own arg wins over it inside the include.
  EXPECT_EQ(d.arguments.size(), 1u);
  EXPECT_EQ(error_of(R"Y(launch:
- include: {file: "$(dirname)/sub/child.launch.yaml"}
- node: {exec: fake_node, name: x, param: [{name: l, value: "$(var leaked)"}]}
)Y").find("undefined launch configuration 'leaked'") != std::string::npos, true);
}

// --- errors ---------------------------------------------------------------------------------

TEST_F(Parser, UnknownCommandLineArgumentIsAnError) {
  const std::string e = error_of("launch:\n- arg: {name: rate, default: '1'}\n", {{"rtae", "2"}});
  EXPECT_NE(e.find("unknown launch argument 'rtae'"), std::string::npos) << e;
  EXPECT_NE(e.find("declared: rate"), std::string::npos) << e;
}

TEST_F(Parser, ArgWithoutDefaultMustBeGiven) {
  const std::string e = error_of("launch:\n- arg: {name: robot}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("arg 'robot' has no default"), std::string::npos) << e;
  EXPECT_EQ(parse("launch:\n- arg: {name: robot}\n", {{"robot", "r1"}}).arguments.at(0).value, "r1");
}

TEST_F(Parser, UnknownKeyIsNamedWithItsPosition) {
  const std::string e = error_of("launch:\n- node:\n    exec: fake_node\n    respwan: true\n");
  EXPECT_NE(e.find("main.launch.yaml:4:5: unknown key 'respwan' in node"), std::string::npos) << e;
}

TEST_F(Parser, UnknownEntityIsNamed) {
  const std::string e = error_of("launch:\n- nod: {exec: fake_node}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:3: unknown entity 'nod'"), std::string::npos) << e;
}

TEST_F(Parser, MissingRequiredKeyIsNamed) {
  const std::string e = error_of("launch:\n- node: {name: a}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required key 'exec'"), std::string::npos) << e;
}

TEST_F(Parser, UnknownExecutableIsNamed) {
  const std::string e = error_of("launch:\n- node: {exec: no_such_node, name: a}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown executable 'no_such_node'"), std::string::npos) << e;
}

TEST_F(Parser, MissingParameterFileIsNamed) {
  const std::string e = error_of("launch:\n- node:\n    exec: fake_node\n    param:\n    - from: /nonexistent/p.yaml\n");
  EXPECT_NE(e.find("main.launch.yaml:5:13: parameter file '/nonexistent/p.yaml' not found"), std::string::npos) << e;
}

TEST_F(Parser, MissingIncludeFileIsNamed) {
  const std::string e = error_of("launch:\n- include: {file: /nonexistent/x.launch.yaml}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("included file '/nonexistent/x.launch.yaml' not found"), std::string::npos) << e;
}

TEST_F(Parser, PathsTheKernelRefusesAreNamedNotThrownAsFilesystemErrors) {
  // A name longer than NAME_MAX makes std::filesystem's throwing overloads raise
  // filesystem_error (ENAMETOOLONG); the fuzzer found the include case. Each is a LaunchError
  // naming where the path was written.
  const std::string long_name = "/tmp/" + std::string(5000, 'x') + ".yaml";
  const std::string include = error_of("launch:\n- include: {file: " + long_name + "}\n");
  EXPECT_NE(include.find("main.launch.yaml:2:"), std::string::npos) << include.substr(0, 200);
  EXPECT_NE(include.find("included file '/tmp/xxx"), std::string::npos) << include.substr(0, 200);
  const std::string param =
      error_of("launch:\n- node:\n    exec: fake_node\n    param:\n    - from: " + long_name + "\n");
  EXPECT_NE(param.find("main.launch.yaml:5:13: parameter file '/tmp/xxx"), std::string::npos) << param.substr(0, 200);
  const std::string cwd = error_of("launch:\n- executable: {cmd: server, cwd: " + long_name + "}\n");
  EXPECT_NE(cwd.find("main.launch.yaml:2:"), std::string::npos) << cwd.substr(0, 200);
  EXPECT_NE(cwd.find("is not a directory"), std::string::npos) << cwd.substr(0, 200);
}

TEST_F(Parser, ErrorInsideAnIncludeNamesTheIncludedFile) {
  dir_.write("bad.launch.yaml", "launch:\n- node: {exec: fake_node, output: loud}\n");
  const std::string e = error_of("launch:\n- include: {file: \"$(dirname)/bad.launch.yaml\"}\n");
  EXPECT_NE(e.find("bad.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("output 'loud'"), std::string::npos) << e;
}

TEST_F(Parser, TextInMemoryParsesAsTheFileDoesWithItsDirectoryForIncludes) {
  // parse_launch_file() reads the file and parses its text with parse_launch_text() (the entry
  // point the fuzzer drives): the same description, $(dirname) and includes beside the path.
  dir_.write("child.launch.yaml", "launch:\n- node: {exec: fake_node, name: child}\n");
  const std::string text =
      "launch:\n- node: {exec: fake_node, name: top, param: [{from: $(dirname)/params.yaml}]}\n"
      "- include: {file: \"$(dirname)/child.launch.yaml\"}\n";
  const LaunchDescription from_file = parse(text);
  const LaunchDescription from_text = parse_launch_text(text, file("never_written.launch.yaml"), options_);
  ASSERT_EQ(from_text.processes.size(), 2U);
  ASSERT_EQ(from_file.processes.size(), from_text.processes.size());
  for (std::size_t i = 0; i < from_text.processes.size(); ++i) {
    EXPECT_EQ(from_text.processes[i].argv, from_file.processes[i].argv);
  }
  EXPECT_EQ(process(from_text, "child").where.file, file("child.launch.yaml"));
  try {
    parse_launch_text("launch:\n- node: {exec: fake_node, output: loud}\n", "in-memory.launch.yaml", options_);
    ADD_FAILURE() << "no LaunchError";
  } catch (const LaunchError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("in-memory.launch.yaml:2:", 0), 0U) << e.what();
  }
}

TEST_F(Parser, IncludeArgTheFileDoesNotDeclareIsAnError) {
  dir_.write("child.launch.yaml", "launch:\n- arg: {name: who, default: x}\n");
  const std::string e = error_of("launch:\n- include:\n    file: \"$(dirname)/child.launch.yaml\"\n    arg: [{name: hwo, value: y}]\n");
  EXPECT_NE(e.find("main.launch.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("declares no arg 'hwo'"), std::string::npos) << e;
}

TEST_F(Parser, BadSubstitutionIsNamedWithItsPosition) {
  const std::string e = error_of("launch:\n- node: {exec: fake_node, name: \"$(find-pkg-share x)\"}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown substitution 'find-pkg-share'"), std::string::npos) << e;
}

TEST_F(Parser, UndefinedVariableIsNamedWithItsPosition) {
  const std::string e = error_of("launch:\n- node:\n    exec: fake_node\n    name: \"$(var nme)\"\n");
  EXPECT_NE(e.find("main.launch.yaml:4:11: undefined launch configuration 'nme'"), std::string::npos) << e;
}

TEST_F(Parser, UnknownPluginIsNamed) {
  const std::string e = error_of(
      "launch:\n- node_container:\n    exec: ddc_container\n    name: box\n    composable_node:\n    - {plugin: demo::Nope}\n");
  EXPECT_NE(e.find("main.launch.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown plugin 'demo::Nope'"), std::string::npos) << e;
  EXPECT_NE(e.find("demo::Talker"), std::string::npos) << e;
}

TEST_F(Parser, DuplicateNameIsAnError) {
  const std::string e = error_of("launch:\n- node: {exec: fake_node, name: a}\n- node: {exec: fake_node, name: a}\n");
  EXPECT_NE(e.find("main.launch.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate name 'a' (first at "), std::string::npos) << e;
}

TEST_F(Parser, ParameterValueOfMixedTypesIsAnError) {
  const std::string e = error_of("launch:\n- node: {exec: fake_node, param: [{name: p, value: [1, abc]}]}\n");
  EXPECT_NE(e.find("main.launch.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("param 'p'"), std::string::npos) << e;
}

TEST_F(Parser, BadRespawnDelayIsAnError) {
  const std::string e = error_of("launch:\n- node: {exec: fake_node, respawn: 'true', respawn_delay: soon}\n");
  EXPECT_NE(e.find("respawn_delay 'soon'"), std::string::npos) << e;
}

TEST_F(Parser, MalformedYamlIsNamedWithItsLine) {
  const std::string e = error_of("launch:\n- node: {exec: fake_node\n");
  EXPECT_NE(e.find("main.launch.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed YAML"), std::string::npos) << e;
}

TEST_F(Parser, FileWithoutLaunchKeyIsAnError) {
  EXPECT_NE(error_of("nodes:\n- node: {exec: fake_node}\n").find("single key 'launch'"), std::string::npos);
}

TEST_F(Parser, CommandLineArgumentSyntax) {
  EXPECT_EQ(parse_launch_argument("a:=b:=c"), (std::pair<std::string, std::string>{"a", "b:=c"}));
  EXPECT_EQ(parse_launch_argument("empty:="), (std::pair<std::string, std::string>{"empty", ""}));
  EXPECT_THROW(parse_launch_argument("novalue"), LaunchError);
}

TEST(SplitCommand, SplitsWordsAndKeepsQuotedSpaces) {
  EXPECT_EQ(split_command("  a  'b c' \"d\"e "), (std::vector<std::string>{"a", "b c", "de"}));
  EXPECT_THROW(split_command("a 'b"), std::invalid_argument);
}

}  // namespace
}  // namespace ddc::launch
