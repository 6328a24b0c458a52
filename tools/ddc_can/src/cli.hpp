#pragma once
// ddc_can: a cantools-like command line for DBC files, candump logs and live CAN traffic.

#include <ostream>
#include <string>
#include <vector>

namespace ddc::can::cli {

/// Exit codes of ddc_can.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;    ///< bad file, bad value, transport failure
inline constexpr int kExitUsage = 2;    ///< unknown command or option
inline constexpr int kExitTimeout = 3;  ///< listen: --count frames not received within --timeout
inline constexpr int kExitWarnings = 4; ///< lint: a file has warnings (quirks the parser read around)

/// Runs one command; `args` excludes the program name. Never throws: errors are printed to
/// `err` (naming the file and line where there is one) and turned into an exit code.
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace ddc::can::cli
