#pragma once
// Waits for a condition without asserting a time: the tests' bound on "soon".
#include <chrono>
#include <thread>

namespace ddc::test {

/// True once @p done() holds, polled every millisecond; false after @p timeout.
template <class Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace ddc::test
