#pragma once
/// @file The ddc_train command line, as a function the tests can call.

#include <iosfwd>
#include <span>
#include <string>

namespace ddc::ddc_train {

/// Runs `ddc_train --dataset FILE --out MODEL [--seed S] [--epochs E] [--batch-size B]
/// [--learning-rate|--lr LR]`. `args` excludes the program name. Prints one line per epoch and a
/// summary to `out`, errors to `err`. Returns 0 on success, 1 on a bad dataset or training
/// failure, 2 on bad usage.
int run(std::span<const std::string> args, std::ostream& out, std::ostream& err);

}  // namespace ddc::ddc_train
