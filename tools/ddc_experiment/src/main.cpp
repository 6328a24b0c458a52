// ddc_experiment: the paper's whole experiment in one process (see cli.hpp / protocol.hpp).
#include <chrono>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "ddc/experiment/cli.hpp"

int main(int argc, char** argv) {
  using ddc::experiment::UsageError;
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (!args.empty() && (args.front() == "--help" || args.front() == "-h")) {
      std::cout << ddc::experiment::usage();
      return 0;
    }
    const auto options = ddc::experiment::parse_cli(args, DDC_CONFIG_DIR);
    const auto start = std::chrono::steady_clock::now();
    const int status = ddc::experiment::run_cli(options, std::cout, std::cerr);
    const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - start;
    rusage usage{};
    ::getrusage(RUSAGE_SELF, &usage);  // ru_maxrss: KiB on Linux
    std::cerr << "ddc_experiment: done in " << wall.count() << " s wall time, peak RSS "
              << usage.ru_maxrss / 1024.0 << " MiB\n";
    return status;
  } catch (const UsageError& e) {
    std::cerr << "ddc_experiment: " << e.what() << "\n" << ddc::experiment::usage();
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ddc_experiment: error: " << e.what() << "\n";
    return 1;
  }
}
