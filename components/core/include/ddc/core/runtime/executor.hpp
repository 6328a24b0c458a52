#pragma once
/// @file
/// One thread that runs a node's callbacks one at a time (subscriptions, services, timers,
/// lifecycle transitions), so node code needs no locks.
///
/// Guarantees (the default every node gets):
/// - One at a time: no two callbacks of one executor ever overlap, whichever thread runs them
///   (its own thread, or a DDS thread in try_run_inline() for Dispatch::InlineWhenIdle).
/// - Nothing of the user's on Fast DDS's threads by default: a DDS listener takes the samples and
///   hands the node a task (post(), see detail::SampleDispatcher); the callback runs on the
///   executor thread, where it may block or call services.
/// - Tasks run in the order they were posted; a task that throws is reported to the error
///   handler and the thread goes on.
///
/// Latency: waking a sleeping thread costs tens of µs on a busy VM, so when the thread runs out
/// of work while work has been arriving densely (one of the last kSpinHistory idle gaps no
/// longer than the idle spin), it first polls for new work for up to that long (yielding the
/// CPU to any other runnable thread at each poll, and going to sleep at once when a yield shows
/// that other threads want the CPU) before it sleeps; a post() that finds it
/// polling needs no wake-up at all. Work that arrives further apart (a 50 Hz stream) never
/// makes it spin. set_idle_spin(0) (or $DDC_EXECUTOR_SPIN_US = 0) turns this off. A thread
/// that may run on one CPU only (taskset, a container's cpuset of one CPU) never spins: the
/// thread it waits for needs that CPU, and on this project's 2-vCPU machine spinning there made
/// the round trips 1.12-1.30x bare Fast DDS where sleeping gave 0.76-0.98x (docs/latency.md).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ddc::core {

class Executor;

/// A periodic callback on an Executor; cancelled when destroyed (hold it as a std::shared_ptr,
/// as rclcpp does). Wall timers use the steady clock; sim timers fire when the sim time passed
/// to Executor::advance_sim_time() reaches their deadline.
class Timer {
 public:
  ~Timer();
  Timer(const Timer&) = delete;
  Timer& operator=(const Timer&) = delete;
  /// Stops the timer; the callback will not start again (idempotent, any thread).
  void cancel();
  std::chrono::nanoseconds period() const { return period_; }

 private:
  friend class Executor;
  struct State;
  Timer(std::shared_ptr<State> state, std::chrono::nanoseconds period)
      : state_(std::move(state)), period_(period) {}
  std::shared_ptr<State> state_;
  std::chrono::nanoseconds period_;
};

class Executor {
 public:
  /// The default idle spin (see the file comment): long enough to cover a round trip to another
  /// process on this machine, so a request/reply or ping/pong exchange finds its thread awake.
  static constexpr std::chrono::microseconds kDefaultIdleSpin{200};
  /// How many recent idle gaps decide whether the thread spins.
  static constexpr int kSpinHistory = 4;

  /// @param thread_name the thread's name (first 15 characters, as shown by top -H).
  /// The idle spin is kDefaultIdleSpin, or $DDC_EXECUTOR_SPIN_US µs when that is set (0 = off).
  explicit Executor(std::string thread_name);
  ~Executor();  ///< stop()
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  /// Starts the thread; tasks posted before start() run then, in order.
  void start();
  /// Lets the running callback finish, then joins the thread; queued tasks are dropped.
  /// Must not be called from the executor thread.
  void stop();
  bool running() const;
  /// True on the thread that is running one of this executor's callbacks right now (the
  /// executor thread, or a DDS thread inside try_run_inline()).
  bool in_callback() const;

  /// Queues @p task (any thread). Exceptions it throws are caught and reported to the error
  /// handler.
  void post(std::function<void()> task);

  /// Runs @p task now on the calling thread when no other callback of this executor is running
  /// (still serialised with all of them), else returns false without blocking. For low-latency
  /// dispatch from DDS listener threads.
  bool try_run_inline(const std::function<void()>& task);

  /// Runs @p task on the executor thread and waits for it, up to @p timeout. Runs it inline
  /// when called from one of this executor's callbacks or when the executor is not running.
  /// @return false when it did not complete in time (it may still run later).
  bool run_sync(const std::function<void()>& task, std::chrono::nanoseconds timeout);

  /// Every @p period on the steady clock, first after one period.
  std::shared_ptr<Timer> add_wall_timer(std::chrono::nanoseconds period, std::function<void()> callback);
  /// Every @p period of sim time, first at @p now_ns + period. When the sim time jumps over
  /// several periods the callback runs once and the next deadline is the first one after it.
  std::shared_ptr<Timer> add_sim_timer(std::chrono::nanoseconds period, std::int64_t now_ns,
                                       std::function<void()> callback);
  /// Fires due sim timers; call on the executor thread when the sim time advances.
  void advance_sim_time(std::int64_t now_ns);
  /// The sim time went back to @p now_ns (a restarted simulation): every sim timer's next
  /// deadline becomes @p now_ns + its period, as if it had been created now.
  void reset_sim_time(std::int64_t now_ns);

  /// Called with the text of an exception a task threw (default: ignored).
  void set_error_handler(std::function<void(const std::string&)> handler);

  /// How long the thread polls for work before it sleeps, when work has been arriving densely
  /// (see the file comment); 0 = always sleep at once. Any thread, any time.
  void set_idle_spin(std::chrono::nanoseconds spin);
  std::chrono::nanoseconds idle_spin() const { return std::chrono::nanoseconds(idle_spin_ns_.load()); }
  /// False while the executor thread may run on one CPU only, so it never spins (see the file
  /// comment); true before start(). The thread reads its CPU affinity when it starts and again
  /// at most once a second while it would spin, so a later taskset takes effect.
  bool may_spin() const { return may_spin_.load(std::memory_order_relaxed); }

 private:
  using SteadyTime = std::chrono::steady_clock::time_point;
  void run();
  void run_guarded(const std::function<void()>& task);
  std::shared_ptr<Timer> add_timer(bool sim, std::chrono::nanoseconds period, std::int64_t first_ns,
                                   std::function<void()> callback);
  /// Runs due wall timers; returns the earliest next deadline (or max). Executor thread only.
  SteadyTime fire_wall_timers();
  /// Executor thread, mutex_ not held: polls posts_ until it differs from @p seen or @p until.
  void spin_until(SteadyTime until, std::uint64_t seen) const;

  /// Held while any callback of this executor runs: serialises the executor thread with
  /// try_run_inline() callers.
  std::mutex callback_mutex_;
  std::string thread_name_;
  std::function<void(const std::string&)> on_error_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  std::vector<std::shared_ptr<Timer::State>> timers_;
  bool stop_ = false;
  bool timers_changed_ = false;  ///< wakes the thread to recompute its timer deadline
  bool started_ = false;
  bool sleeping_ = false;  ///< the thread waits on wake_: post() must notify it
  /// Bumped (under mutex_) by everything that gives the thread work, so a spinning thread sees
  /// it without the mutex.
  std::atomic<std::uint64_t> posts_{0};
  std::atomic<std::int64_t> idle_spin_ns_;
  /// The executor thread may run on more than one CPU (its affinity, re-read at most once a
  /// second: see may_spin()).
  std::atomic<bool> may_spin_{true};
  std::thread thread_;
};

}  // namespace ddc::core
