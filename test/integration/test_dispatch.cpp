// detail::SampleDispatcher on its own (no DDS): a fake reader whose take() pops a queue stands in
// for the DataReader, and test threads stand in for Fast DDS's listener threads. Checked: every
// sample reaches the callback once, in the reader's order, on the executor thread; the queue
// keeps the newest `depth` samples and counts the rest; a throwing callback loses none of the
// samples after it; InlineWhenIdle keeps the order when some samples were queued; without an
// executor concurrent notifications never overlap; the hand-over time a DDC_LATENCY_TRACE build
// gives the callback (bench_runtime's stages). No test asserts a duration.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "eventually.hpp"
#include "ddc/core/latency_trace.hpp"
#include "ddc/core/runtime/dispatch.hpp"

namespace {

using ddc::test::eventually;

using namespace std::chrono_literals;
namespace core = ddc::core;

/// A reader's history: write() appends, take() pops the oldest.
class FakeReader {
 public:
  void write(int value) {
    std::lock_guard lock(mutex_);
    history_.push_back(value);
  }
  bool take(int& out) {
    std::lock_guard lock(mutex_);
    if (history_.empty()) return false;
    out = history_.front();
    history_.pop_front();
    return true;
  }

 private:
  std::mutex mutex_;
  std::deque<int> history_;
};

/// What the callback saw, and whether two callbacks overlapped or one ran off the executor.
struct Sink {
  std::mutex mutex;
  std::vector<int> seen;
  std::atomic<int> inside{0};
  std::atomic<bool> overlapped{false};
  void operator()(int value) {
    if (inside.fetch_add(1) != 0) overlapped = true;
    {
      std::lock_guard lock(mutex);
      seen.push_back(value);
    }
    inside.fetch_sub(1);
  }
  std::size_t count() {
    std::lock_guard lock(mutex);
    return seen.size();
  }
  std::vector<int> values() {
    std::lock_guard lock(mutex);
    return seen;
  }
};

/// Blocks the executor thread until release() (a callback that is still running).
class Gate {
 public:
  void hold(core::Executor& executor) {
    executor.post([this] {
      std::unique_lock lock(mutex_);
      held_ = true;
      changed_.notify_all();
      changed_.wait(lock, [this] { return released_; });
      finished_ = true;
      changed_.notify_all();
    });
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return held_; });
  }
  /// Lets the blocking callback return, and waits until it has (the Gate may then go).
  void release() {
    std::unique_lock lock(mutex_);
    released_ = true;
    changed_.notify_all();
    changed_.wait(lock, [this] { return finished_; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool held_ = false;
  bool released_ = false;
  bool finished_ = false;
};

using Dispatcher = core::detail::SampleDispatcher<int>;

std::shared_ptr<Dispatcher> make_dispatcher(FakeReader& reader, std::function<void(const int&)> callback,
                                            core::Executor* executor, core::Dispatch dispatch, std::size_t depth) {
  return std::make_shared<Dispatcher>([&reader](int& out) { return reader.take(out); }, std::move(callback),
                                      executor, dispatch, depth);
}

TEST(SampleDispatcher, ExecutorDispatchDeliversEverySampleInOrderOnTheExecutorThread) {
  core::Executor executor("test_dispatch");
  executor.start();
  FakeReader reader;
  Sink sink;
  std::atomic<bool> off_executor{false};
  auto dispatcher = make_dispatcher(
      reader,
      [&](const int& v) {
        if (!executor.in_callback()) off_executor = true;
        sink(v);
      },
      &executor, core::Dispatch::Executor, 100000);
  // Two "listener threads" notify at once (a DDS thread and the thread that starts the reader).
  constexpr int kSamples = 20000;
  std::thread writer([&] {
    for (int i = 0; i < kSamples; ++i) {
      reader.write(i);
      dispatcher->on_data();
    }
  });
  std::thread other([&] {
    for (int i = 0; i < kSamples; ++i) dispatcher->on_data();
  });
  writer.join();
  other.join();
  ASSERT_TRUE(eventually([&] { return sink.count() == kSamples; })) << sink.count() << " of " << kSamples;
  const std::vector<int> seen = sink.values();
  for (int i = 0; i < kSamples; ++i) ASSERT_EQ(seen[i], i) << "at " << i;
  EXPECT_FALSE(sink.overlapped);
  EXPECT_FALSE(off_executor) << "a callback ran on a listener thread";
  EXPECT_EQ(dispatcher->dropped(), 0U);
}

TEST(SampleDispatcher, TheQueueKeepsTheNewestDepthSamplesWhileTheExecutorIsBusy) {
  core::Executor executor("test_dispatch");
  executor.start();
  FakeReader reader;
  Sink sink;
  auto dispatcher = make_dispatcher(reader, std::ref(sink), &executor, core::Dispatch::Executor, 3);
  Gate gate;
  gate.hold(executor);
  for (int i = 0; i < 10; ++i) {
    reader.write(i);
    dispatcher->on_data();
  }
  EXPECT_EQ(sink.count(), 0U) << "the busy executor ran a callback";
  gate.release();
  ASSERT_TRUE(eventually([&] { return sink.count() == 3; }));
  EXPECT_EQ(sink.values(), (std::vector<int>{7, 8, 9}));
  EXPECT_EQ(dispatcher->dropped(), 7U);
}

TEST(SampleDispatcher, ACallbackSeesWhenTheListenerHandedItOverInATraceBuildOnly) {
  core::Executor executor("test_dispatch");
  executor.start();
  FakeReader reader;
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, std::int64_t>> handed_and_called;  // per callback
  auto dispatcher = make_dispatcher(
      reader,
      [&](const int&) {
        const std::int64_t called = core::trace::now_ns();
        std::lock_guard lock(mutex);
        handed_and_called.emplace_back(core::trace::handed_over_ns(), called);
      },
      &executor, core::Dispatch::Executor, 10);
  Gate gate;
  gate.hold(executor);  // the sample waits in the queue: the hand-over precedes the callback
  const std::int64_t before = core::trace::now_ns();
  reader.write(1);
  dispatcher->on_data();
  gate.release();
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(mutex);
    return handed_and_called.size() == 1;
  }));
  const auto [handed, called] = handed_and_called.front();
#if DDC_LATENCY_TRACE
  EXPECT_GE(handed, before) << "the hand-over time predates the notification";
  EXPECT_LE(handed, called) << "the hand-over time is after the callback started";
#else
  (void)before;
  (void)called;
  EXPECT_EQ(handed, 0) << "a release build must not take hand-over times";
#endif
}

TEST(SampleDispatcher, AThrowingCallbackLosesNoSampleAfterIt) {
  core::Executor executor("test_dispatch");
  std::mutex errors_mutex;
  std::vector<std::string> errors;
  executor.set_error_handler([&](const std::string& e) {
    std::lock_guard lock(errors_mutex);
    errors.push_back(e);
  });
  executor.start();
  FakeReader reader;
  Sink sink;
  auto dispatcher = make_dispatcher(
      reader,
      [&](const int& v) {
        sink(v);
        if (v == 1) throw std::runtime_error("sample 1 is bad");
      },
      &executor, core::Dispatch::Executor, 10);
  Gate gate;
  gate.hold(executor);  // all four are queued and handed over in one run
  for (int i = 0; i < 4; ++i) {
    reader.write(i);
    dispatcher->on_data();
  }
  gate.release();
  ASSERT_TRUE(eventually([&] { return sink.count() == 4; })) << sink.count();
  EXPECT_EQ(sink.values(), (std::vector<int>{0, 1, 2, 3}));
  ASSERT_TRUE(eventually([&] {
    std::lock_guard lock(errors_mutex);
    return errors.size() == 1;
  }));
  std::lock_guard lock(errors_mutex);
  EXPECT_EQ(errors[0], "sample 1 is bad");
}

TEST(SampleDispatcher, InlineWhenIdleRunsOnTheListenerThreadWhenIdleAndKeepsTheOrderWhenNot) {
  core::Executor executor("test_dispatch");
  executor.start();
  FakeReader reader;
  Sink sink;
  std::atomic<int> inline_runs{0};
  const auto listener = std::this_thread::get_id();
  auto dispatcher = make_dispatcher(
      reader,
      [&](const int& v) {
        if (std::this_thread::get_id() == listener) inline_runs.fetch_add(1);
        sink(v);
      },
      &executor, core::Dispatch::InlineWhenIdle, 1000);
  // Idle executor: the listener thread runs the callback itself.
  reader.write(0);
  dispatcher->on_data();
  ASSERT_EQ(sink.count(), 1U);
  EXPECT_EQ(inline_runs.load(), 1);
  // Busy executor: queued; then, racing the queued run, more samples arrive inline or queued.
  int next = 1;
  for (int round = 0; round < 200; ++round) {
    Gate gate;
    gate.hold(executor);
    for (int i = 0; i < 3; ++i) {
      reader.write(next++);
      dispatcher->on_data();
    }
    gate.release();
    for (int i = 0; i < 3; ++i) {
      reader.write(next++);
      dispatcher->on_data();
    }
  }
  ASSERT_TRUE(eventually([&] { return sink.count() == static_cast<std::size_t>(next); })) << sink.count();
  const std::vector<int> seen = sink.values();
  for (int i = 0; i < next; ++i) ASSERT_EQ(seen[i], i) << "at " << i;
  EXPECT_FALSE(sink.overlapped);
}

TEST(SampleDispatcher, WithoutAnExecutorConcurrentNotificationsNeverOverlap) {
  FakeReader reader;
  Sink sink;
  auto dispatcher = make_dispatcher(reader, std::ref(sink), nullptr, core::Dispatch::Executor, 1);
  constexpr int kThreads = 4, kPerThread = 5000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < kPerThread; ++i) {
        reader.write(1);
        dispatcher->on_data();
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(sink.count(), static_cast<std::size_t>(kThreads * kPerThread)) << "a notification was lost";
  EXPECT_FALSE(sink.overlapped);
  EXPECT_EQ(dispatcher->dropped(), 0U) << "without an executor nothing is queued";
}

}  // namespace
