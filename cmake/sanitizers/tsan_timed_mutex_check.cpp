// A check of the TSan build's pthread_mutex_clocklock interceptor (sanitizer_defaults.cpp):
// two threads share a counter under a std::timed_mutex taken with try_lock_for, the way Fast
// DDS takes its mutexes. Without the interceptor TSan misses every acquisition and reports an
// "unlock of an unlocked mutex" and a data race on the counter; the TSan runtime then exits
// with status 66 and the ctest entry sanitize.tsan_sees_timed_mutex_locks fails.

#include <chrono>
#include <cstdio>
#include <mutex>
#include <thread>

int main() {
  constexpr int kRounds = 1000;
  std::timed_mutex mutex;
  int counter = 0;
  auto work = [&] {
    for (int i = 0; i < kRounds; ++i) {
      std::unique_lock lock(mutex, std::chrono::seconds(10));  // try_lock_for
      if (!lock.owns_lock()) {
        std::fprintf(stderr, "try_lock_for gave up after 10 s\n");
        return;
      }
      ++counter;
    }
  };
  std::thread other(work);
  work();
  other.join();
  if (counter != 2 * kRounds) {
    std::fprintf(stderr, "counter %d, expected %d\n", counter, 2 * kRounds);
    return 1;
  }
  return 0;
}
