#include "ddc/launch/exec_resolver.hpp"

#include <gtest/gtest.h>

#include "launch_test_util.hpp"

namespace ddc::launch {
namespace {

using test::TempDir;

TEST(ExecResolver, NameWithSlashIsAPath) {
  TempDir dir;
  const std::string exe = dir.executable("bin/prog");
  const ExecResolver resolver({}, "", "");
  EXPECT_EQ(resolver.resolve(exe), exe);
  EXPECT_FALSE(resolver.resolve(dir.path() + "/bin/missing"));
}

TEST(ExecResolver, ExecPathWinsOverTheBuildTree) {
  TempDir dir;
  const std::string mine = dir.executable("mine/node");
  const std::string built = dir.executable("build/node");
  const ExecResolver resolver({{"node", built}}, dir.path() + "/empty:" + dir.path() + "/mine", "");
  EXPECT_EQ(resolver.resolve("node"), mine);
}

TEST(ExecResolver, BuildTreeWinsOverPath) {
  TempDir dir;
  const std::string built = dir.executable("build/node");
  dir.executable("usr/node");
  const ExecResolver resolver({{"node", built}}, "", dir.path() + "/usr");
  EXPECT_EQ(resolver.resolve("node"), built);
}

TEST(ExecResolver, FallsBackToPath) {
  TempDir dir;
  const std::string on_path = dir.executable("usr/tool");
  const ExecResolver resolver({}, "", dir.path() + "/nothing:" + dir.path() + "/usr");
  EXPECT_EQ(resolver.resolve("tool"), on_path);
}

TEST(ExecResolver, SkipsFilesThatAreNotExecutable) {
  TempDir dir;
  dir.write("first/tool", "data");
  const std::string second = dir.executable("second/tool");
  const ExecResolver resolver({}, dir.path() + "/first:" + dir.path() + "/second", "");
  EXPECT_EQ(resolver.resolve("tool"), second);
}

TEST(ExecResolver, ExplainsABuildTargetThatIsNotBuilt) {
  const ExecResolver resolver({{"controller", "/nonexistent/build/controller"}}, "", "");
  EXPECT_FALSE(resolver.resolve("controller"));
  EXPECT_NE(resolver.explain_missing("controller").find("not built yet"), std::string::npos);
  EXPECT_NE(resolver.explain_missing("other").find("not in DDC_EXEC_PATH"), std::string::npos);
}

}  // namespace
}  // namespace ddc::launch
