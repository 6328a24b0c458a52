// ddc_example_talker: the smallest complete lifecycle node. While active it publishes a counter
// on `counter` at rate_hz. Try it:
//   ddc_example_talker --param rate_hz:=5 &
//   ddcctl lifecycle set talker configure && ddcctl lifecycle set talker activate
//   ddcctl topic echo counter --once
//   ddcctl param set talker prefix ""      # rejected: prefix must not be empty
#include "ddc/core/runtime/run_node.hpp"
#include "talker_node.hpp"

int main(int argc, char** argv) { return ddc::core::run_node<ddc::examples::Talker>(argc, argv, "talker"); }
