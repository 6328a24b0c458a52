#pragma once
/// @file
/// ROS 2 launch substitutions inside a string: `$(var NAME)`, `$(env NAME)`,
/// `$(env NAME DEFAULT)`, `$(dirname)`, nested in text and in each other
/// ("$(var config)/ddc_$(var which).yaml", "$(env HOME $(var fallback))"). An argument may be
/// single-quoted to hold spaces: `$(env NAME 'a b')`.

#include <map>
#include <string>
#include <string_view>

namespace ddc::launch {

/// What substitutions read.
struct SubstitutionContext {
  const std::map<std::string, std::string>* variables = nullptr;    ///< launch configurations
  const std::map<std::string, std::string>* environment = nullptr;  ///< the launch's environment
  std::string dirname;  ///< directory of the file being parsed (absolute)
};

/// Expands every substitution in @p text. @throws std::invalid_argument with a message naming
/// the substitution: "undefined launch configuration 'x' in '$(var x)'", "environment variable
/// 'X' is not set", "unknown substitution 'find-pkg-share'", "unterminated '$('". The parser adds
/// file:line:col.
std::string substitute(std::string_view text, const SubstitutionContext& context);

}  // namespace ddc::launch
