#include <iostream>
#include <string>
#include <vector>

#include "ddc/ddc_train/cli.hpp"

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  return ddc::ddc_train::run(args, std::cout, std::cerr);
}
