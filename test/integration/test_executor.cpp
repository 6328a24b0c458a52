// The executor on its own (no DDS): one callback at a time whatever thread posts or runs
// inline, posting order kept, work posted while the thread spins or sleeps is run, the idle
// spin's settings; a thread confined to one CPU never spins. No test asserts a time.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include <sched.h>

#include "eventually.hpp"
#include "ddc/core/runtime/executor.hpp"

namespace {

using ddc::test::eventually;

using namespace std::chrono_literals;
namespace core = ddc::core;

/// Counts callbacks and notes whether two ever overlapped.
struct OverlapProbe {
  std::atomic<int> inside{0};
  std::atomic<int> done{0};
  std::atomic<bool> overlapped{false};
  void run() {
    if (inside.fetch_add(1) != 0) overlapped = true;
    std::this_thread::yield();  // widen the window in which an overlap would be seen
    inside.fetch_sub(1);
    done.fetch_add(1);
  }
};

/// Posts and inline runs from several threads at once, with the idle spin @p spin.
void expect_one_at_a_time(std::chrono::nanoseconds spin) {
  core::Executor executor("test_exec");
  executor.set_idle_spin(spin);
  executor.start();
  OverlapProbe probe;
  auto timer = executor.add_wall_timer(1ms, [&] { probe.run(); });
  constexpr int kThreads = 4, kPerThread = 2000;
  std::atomic<int> issued{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const std::function<void()> task = [&] { probe.run(); };
        // Half the threads ask for inline runs (as InlineWhenIdle DDS listeners do).
        if (t % 2 == 0 || !executor.try_run_inline(task)) executor.post(task);
        issued.fetch_add(1);
        if (i % 64 == 0) std::this_thread::sleep_for(50us);  // let the thread go idle now and then
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const int ticks_before = probe.done.load();
  EXPECT_TRUE(eventually([&] { return probe.done.load() >= kThreads * kPerThread; }))
      << probe.done.load() << " of " << kThreads * kPerThread << " tasks ran";
  timer->cancel();
  executor.stop();
  EXPECT_GE(issued.load(), kThreads * kPerThread);
  EXPECT_GT(ticks_before, 0);
  EXPECT_FALSE(probe.overlapped) << "two callbacks of one executor ran at the same time";
}

TEST(RuntimeExecutor, CallbacksNeverOverlapWithTheIdleSpin) { expect_one_at_a_time(core::Executor::kDefaultIdleSpin); }

TEST(RuntimeExecutor, CallbacksNeverOverlapWithoutTheIdleSpin) { expect_one_at_a_time(0ns); }

TEST(RuntimeExecutor, TasksRunInPostingOrder) {
  core::Executor executor("test_exec");
  executor.start();
  std::vector<int> seen;
  constexpr int kTasks = 5000;
  for (int i = 0; i < kTasks; ++i) {
    executor.post([&seen, i] { seen.push_back(i); });  // the executor thread only: no lock
    if (i % 500 == 0) std::this_thread::sleep_for(2ms);  // the thread spins, then sleeps
  }
  std::atomic<bool> finished{false};
  executor.post([&] { finished = true; });
  ASSERT_TRUE(eventually([&] { return finished.load(); }));
  executor.stop();
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kTasks));
  for (int i = 0; i < kTasks; ++i) ASSERT_EQ(seen[static_cast<std::size_t>(i)], i);
}

/// Work that arrives while the thread sleeps (long after the spin), and again while it spins.
TEST(RuntimeExecutor, WorkPostedAfterItWentToSleepOrWhileItSpinsIsRun) {
  for (const auto spin : {std::chrono::nanoseconds(0), std::chrono::nanoseconds(50ms), std::chrono::nanoseconds(200us)}) {
    core::Executor executor("test_exec");
    executor.set_idle_spin(spin);
    executor.start();
    std::atomic<int> runs{0};
    for (int i = 0; i < 20; ++i) {
      executor.post([&] { runs.fetch_add(1); });
      ASSERT_TRUE(eventually([&] { return runs.load() == i + 1; })) << "spin " << spin.count() << " ns, task " << i;
      std::this_thread::sleep_for(i % 2 == 0 ? 0ms : 3ms);
    }
    executor.stop();
  }
}

TEST(RuntimeExecutor, WallTimersFireWhileTheThreadSpins) {
  core::Executor executor("test_exec");
  executor.set_idle_spin(20ms);  // far longer than the period: the timer must end the spin
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_wall_timer(1ms, [&] { ticks.fetch_add(1); });
  std::atomic<int> posts{0};
  executor.post([&] { posts.fetch_add(1); });
  EXPECT_TRUE(eventually([&] { return ticks.load() >= 20; })) << ticks.load() << " ticks";
  EXPECT_EQ(posts.load(), 1);
  executor.stop();
}

TEST(RuntimeExecutor, StopReturnsWhileTheThreadSpins) {
  core::Executor executor("test_exec");
  executor.set_idle_spin(std::chrono::seconds(1));
  executor.start();
  std::atomic<bool> ran{false};
  executor.post([&] { ran = true; });
  ASSERT_TRUE(eventually([&] { return ran.load(); }));
  executor.stop();  // would hang for good if the spin ignored stop (the test's timeout says so)
  EXPECT_FALSE(executor.running());
}

/// The CPUs the calling thread may run on.
cpu_set_t allowed_cpus() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  EXPECT_EQ(sched_getaffinity(0, sizeof allowed, &allowed), 0);
  return allowed;
}

/// One CPU of @p allowed.
cpu_set_t one_of(const cpu_set_t& allowed) {
  cpu_set_t one;
  CPU_ZERO(&one);
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &allowed)) {
      CPU_SET(cpu, &one);
      break;
    }
  }
  return one;
}

TEST(RuntimeExecutor, AThreadThatMayRunOnOneCpuOnlyNeverSpins) {
  const cpu_set_t allowed = allowed_cpus();
  if (CPU_COUNT(&allowed) < 2) GTEST_SKIP() << "this process may run on one CPU only";
  {
    core::Executor executor("test_exec");
    executor.start();
    ASSERT_TRUE(executor.run_sync([] {}, 5s));
    EXPECT_TRUE(executor.may_spin()) << "the thread may run on " << CPU_COUNT(&allowed) << " CPUs";
  }
  // Started from a thread pinned to one CPU: the executor thread inherits that affinity.
  std::thread pinned([&] {
    const cpu_set_t one = one_of(allowed);
    ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
    core::Executor executor("test_exec");
    executor.set_idle_spin(200us);
    executor.start();
    ASSERT_TRUE(executor.run_sync([] {}, 5s));
    EXPECT_FALSE(executor.may_spin()) << "pinned to one CPU, the thread would spin";
    EXPECT_EQ(executor.idle_spin(), std::chrono::nanoseconds(200us)) << "the setting itself is unchanged";
  });
  pinned.join();
  // Pinned after it started (taskset on a running process): seen while work arrives densely.
  core::Executor executor("test_exec");
  executor.set_idle_spin(200us);  // the affinity is re-read only where the thread would spin
  executor.start();
  ASSERT_TRUE(executor.run_sync(
      [&] {
        const cpu_set_t one = one_of(allowed);
        ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
      },
      5s));
  std::atomic<int> runs{0};
  EXPECT_TRUE(eventually(
      [&] {
        for (int i = 0; i < 100; ++i) {
          executor.post([&runs] { runs.fetch_add(1); });
          std::this_thread::sleep_for(50us);  // dense: each idle gap far below the 200 µs spin
        }
        return !executor.may_spin();
      },
      30s))
      << "the executor thread, pinned to one CPU, still spins after " << runs.load() << " tasks";
}

TEST(RuntimeExecutor, IdleSpinSettingsAreChecked) {
  core::Executor executor("test_exec");
  EXPECT_EQ(executor.idle_spin(), std::chrono::nanoseconds(core::Executor::kDefaultIdleSpin));
  executor.set_idle_spin(0ns);
  EXPECT_EQ(executor.idle_spin(), 0ns);
  EXPECT_THROW(executor.set_idle_spin(-1ns), std::invalid_argument);

  ::setenv("DDC_EXECUTOR_SPIN_US", "50", 1);
  EXPECT_EQ(core::Executor("test_exec").idle_spin(), std::chrono::nanoseconds(50us));
  ::setenv("DDC_EXECUTOR_SPIN_US", "0", 1);
  EXPECT_EQ(core::Executor("test_exec").idle_spin(), 0ns);
  for (const char* bad : {"-1", "12us", "x", "2000000"}) {
    ::setenv("DDC_EXECUTOR_SPIN_US", bad, 1);
    try {
      core::Executor e("test_exec");
      ADD_FAILURE() << "DDC_EXECUTOR_SPIN_US=" << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("DDC_EXECUTOR_SPIN_US"), std::string::npos) << e.what();
    }
  }
  ::unsetenv("DDC_EXECUTOR_SPIN_US");
}

}  // namespace
