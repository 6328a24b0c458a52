#include "ddc/launch/substitution.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

namespace ddc::launch {
namespace {

class Substitution : public ::testing::Test {
 protected:
  std::string run(const std::string& text) { return substitute(text, {&variables_, &environment_, "/launch/dir"}); }
  std::string error_of(const std::string& text) {
    try {
      run(text);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  }
  std::map<std::string, std::string> variables_{{"config", "/cfg"}, {"which", "best"}, {"name", "HOME_X"}};
  std::map<std::string, std::string> environment_{{"HOME_X", "/home/x"}};
};

TEST_F(Substitution, LeavesPlainTextAlone) { EXPECT_EQ(run("plain text (with parens)"), "plain text (with parens)"); }

TEST_F(Substitution, ExpandsSeveralVarsInsideText) {
  EXPECT_EQ(run("$(var config)/ddc_$(var which).yaml"), "/cfg/ddc_best.yaml");
}

TEST_F(Substitution, ReadsTheEnvironment) { EXPECT_EQ(run("$(env HOME_X)/data"), "/home/x/data"); }

TEST_F(Substitution, EnvFallsBackToItsDefault) { EXPECT_EQ(run("$(env NOT_SET_X 42)"), "42"); }

TEST_F(Substitution, QuotedDefaultKeepsSpaces) { EXPECT_EQ(run("$(env NOT_SET_X 'a b')"), "a b"); }

TEST_F(Substitution, ExpandsNestedSubstitutions) {
  EXPECT_EQ(run("$(env $(var name))"), "/home/x");
  EXPECT_EQ(run("$(env NOT_SET_X $(var config)/x)"), "/cfg/x");
}

TEST_F(Substitution, DirnameIsTheDirectoryOfTheFile) { EXPECT_EQ(run("$(dirname)/../config"), "/launch/dir/../config"); }

TEST_F(Substitution, UndefinedVarIsNamed) {
  EXPECT_EQ(error_of("x $(var nope) y"), "undefined launch configuration 'nope' in '$(var nope)'");
}

TEST_F(Substitution, UnsetEnvWithoutDefaultIsNamed) {
  EXPECT_NE(error_of("$(env NOT_SET_X)").find("environment variable 'NOT_SET_X' is not set"), std::string::npos);
}

TEST_F(Substitution, UnknownSubstitutionIsNamed) {
  EXPECT_NE(error_of("$(find-pkg-share foo)/x").find("unknown substitution 'find-pkg-share'"), std::string::npos);
}

TEST_F(Substitution, UnterminatedSubstitutionIsAnError) {
  EXPECT_NE(error_of("$(var config").find("unterminated '$('"), std::string::npos);
}

TEST_F(Substitution, WrongArgumentCountIsAnError) {
  EXPECT_NE(error_of("$(var a b)").find("var takes one name"), std::string::npos);
  EXPECT_NE(error_of("$(dirname x)").find("dirname takes no argument"), std::string::npos);
}

}  // namespace
}  // namespace ddc::launch
