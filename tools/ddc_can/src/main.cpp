// ddc_can — inspect DBC files, decode candump logs and live CAN traffic, send test frames.
#include <iostream>
#include <string>
#include <vector>

#include "cli.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return ddc::can::cli::run(args, std::cout, std::cerr);
}
