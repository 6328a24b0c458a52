#pragma once
/// @file
/// Runs a helper program to completion and captures its output (the `--check-params` and
/// `--list-plugins` probes of ddc_launch).

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace ddc::launch {

struct CommandResult {
  int exit_code = -1;     ///< -1 when killed (signal or the timeout)
  bool timed_out = false;
  std::string output;     ///< stdout and stderr, interleaved
};

/// Runs @p argv (argv[0] a path) with @p environment, killing it after @p timeout.
/// @throws std::runtime_error when it cannot be started.
CommandResult run_command(const std::vector<std::string>& argv, const std::map<std::string, std::string>& environment,
                          std::chrono::milliseconds timeout);

}  // namespace ddc::launch
