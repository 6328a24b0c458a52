#include "ddc/core/runtime/executor.hpp"

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <future>
#include <stdexcept>

#include <pthread.h>
#include <sched.h>

namespace ddc::core {

struct Timer::State {
  bool sim = false;
  std::chrono::nanoseconds period{};
  std::int64_t next_ns = 0;  ///< steady_clock ns (wall) or sim ns
  std::function<void()> callback;
  std::atomic<bool> cancelled{false};
};

Timer::~Timer() { cancel(); }
void Timer::cancel() { state_->cancelled.store(true); }

namespace {
/// The executor whose callback this thread is running (nullptr outside callbacks).
thread_local const Executor* t_current = nullptr;

/// Marks the calling thread as running a callback of @p executor for its lifetime.
class CallbackScope {
 public:
  explicit CallbackScope(const Executor* executor) : previous_(t_current) { t_current = executor; }
  ~CallbackScope() { t_current = previous_; }
  CallbackScope(const CallbackScope&) = delete;
  CallbackScope& operator=(const CallbackScope&) = delete;

 private:
  const Executor* previous_;
};

std::int64_t steady_ns(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
/// kDefaultIdleSpin, or $DDC_EXECUTOR_SPIN_US (whole µs, 0 = off) when set.
std::int64_t default_idle_spin_ns() {
  const char* text = std::getenv("DDC_EXECUTOR_SPIN_US");
  if (text == nullptr || *text == '\0') {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Executor::kDefaultIdleSpin).count();
  }
  char* end = nullptr;
  const long long us = std::strtoll(text, &end, 10);
  if (*end != '\0' || us < 0 || us > 1'000'000) {
    throw std::invalid_argument(std::string("DDC_EXECUTOR_SPIN_US = '") + text +
                                "': must be a whole number of microseconds in [0, 1000000]");
  }
  return us * 1000;
}

/// True when the calling thread may run on more than one CPU (also when its affinity cannot be
/// read).
bool several_cpus_allowed() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return true;
  return CPU_COUNT(&allowed) > 1;
}

std::int64_t next_deadline(std::int64_t deadline, std::int64_t period, std::int64_t now) {
  deadline += period;
  if (deadline <= now) deadline += ((now - deadline) / period + 1) * period;
  return deadline;
}
}  // namespace

Executor::Executor(std::string thread_name)
    : thread_name_(std::move(thread_name)), idle_spin_ns_(default_idle_spin_ns()) {}

Executor::~Executor() { stop(); }

void Executor::start() {
  std::lock_guard lock(mutex_);
  if (started_) return;
  started_ = true;
  thread_ = std::thread([this] { run(); });
}

void Executor::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    posts_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  // Wait for a callback running inline on a DDS thread; none starts after stop_ is set.
  { std::lock_guard token(callback_mutex_); }
  std::lock_guard lock(mutex_);
  tasks_.clear();
  timers_.clear();
}

bool Executor::running() const {
  std::lock_guard lock(mutex_);
  return started_ && !stop_;
}

void Executor::post(std::function<void()> task) {
  bool sleeping = false;
  {
    std::lock_guard lock(mutex_);
    if (stop_) return;
    tasks_.push_back(std::move(task));
    posts_.fetch_add(1, std::memory_order_release);
    sleeping = sleeping_;
  }
  // A thread that is running or polling for work sees the task without a wake-up.
  if (sleeping) wake_.notify_one();
}

bool Executor::in_callback() const { return t_current == this; }

bool Executor::try_run_inline(const std::function<void()>& task) {
  std::unique_lock token(callback_mutex_, std::try_to_lock);
  if (!token.owns_lock()) return false;
  {
    std::lock_guard lock(mutex_);
    if (!started_ || stop_) return false;
  }
  CallbackScope scope(this);
  run_guarded(task);
  return true;
}

bool Executor::run_sync(const std::function<void()>& task, std::chrono::nanoseconds timeout) {
  if (in_callback() || !running()) {
    run_guarded(task);
    return true;
  }
  auto done = std::make_shared<std::promise<void>>();
  std::future<void> finished = done->get_future();
  post([task, done] {
    try {
      task();
    } catch (...) {
      done->set_exception(std::current_exception());
      return;
    }
    done->set_value();
  });
  if (finished.wait_for(timeout) != std::future_status::ready) return false;
  finished.get();  // rethrows the task's exception
  return true;
}

std::shared_ptr<Timer> Executor::add_wall_timer(std::chrono::nanoseconds period,
                                                std::function<void()> callback) {
  return add_timer(false, period, steady_ns(std::chrono::steady_clock::now()) + period.count(),
                   std::move(callback));
}

std::shared_ptr<Timer> Executor::add_sim_timer(std::chrono::nanoseconds period, std::int64_t now_ns,
                                               std::function<void()> callback) {
  return add_timer(true, period, now_ns + period.count(), std::move(callback));
}

std::shared_ptr<Timer> Executor::add_timer(bool sim, std::chrono::nanoseconds period,
                                           std::int64_t first_ns, std::function<void()> callback) {
  if (period.count() <= 0) throw std::invalid_argument("timer period must be > 0");
  auto state = std::make_shared<Timer::State>();
  state->sim = sim;
  state->period = period;
  state->next_ns = first_ns;
  state->callback = std::move(callback);
  {
    std::lock_guard lock(mutex_);
    timers_.push_back(state);
    timers_changed_ = true;
    posts_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_one();
  return std::shared_ptr<Timer>(new Timer(state, period));
}

void Executor::advance_sim_time(std::int64_t now_ns) {
  std::vector<std::shared_ptr<Timer::State>> due;
  {
    std::lock_guard lock(mutex_);
    for (const auto& t : timers_) {
      if (t->sim && !t->cancelled && t->next_ns <= now_ns) {
        t->next_ns = next_deadline(t->next_ns, t->period.count(), now_ns);
        due.push_back(t);
      }
    }
  }
  for (const auto& t : due) {
    if (!t->cancelled) run_guarded(t->callback);
  }
}

void Executor::reset_sim_time(std::int64_t now_ns) {
  std::lock_guard lock(mutex_);
  for (const auto& t : timers_) {
    if (t->sim) t->next_ns = now_ns + t->period.count();
  }
}

void Executor::set_error_handler(std::function<void(const std::string&)> handler) {
  std::lock_guard lock(mutex_);
  on_error_ = std::move(handler);
}

void Executor::set_idle_spin(std::chrono::nanoseconds spin) {
  if (spin.count() < 0) throw std::invalid_argument("idle spin must be >= 0");
  idle_spin_ns_.store(spin.count(), std::memory_order_relaxed);
}

void Executor::spin_until(SteadyTime until, std::uint64_t seen) const {
  // sched_yield: on a busy machine any runnable thread (the DDS thread about to deliver the
  // very data awaited here, among others) goes first; on an idle one it returns at once. A
  // yield that took long means other threads want this CPU: then spinning only queues this
  // thread behind them (a sleeping thread is woken ahead of them), so it goes to sleep.
  constexpr auto kBusyYield = std::chrono::microseconds(20);
  auto now = std::chrono::steady_clock::now();
  while (posts_.load(std::memory_order_acquire) == seen && now < until) {
    sched_yield();
    const auto after = std::chrono::steady_clock::now();
    if (after - now > kBusyYield) return;
    now = after;
  }
}

void Executor::run_guarded(const std::function<void()>& task) {
  try {
    task();
  } catch (const std::exception& e) {
    std::function<void(const std::string&)> handler;
    {
      std::lock_guard lock(mutex_);
      handler = on_error_;
    }
    if (handler) handler(e.what());
  } catch (...) {
    std::function<void(const std::string&)> handler;
    {
      std::lock_guard lock(mutex_);
      handler = on_error_;
    }
    if (handler) handler("unknown exception");
  }
}

Executor::SteadyTime Executor::fire_wall_timers() {
  const std::int64_t now = steady_ns(std::chrono::steady_clock::now());
  std::vector<std::shared_ptr<Timer::State>> due;
  std::int64_t earliest = std::numeric_limits<std::int64_t>::max();
  {
    std::lock_guard lock(mutex_);
    std::erase_if(timers_, [](const auto& t) { return t->cancelled.load(); });
    for (const auto& t : timers_) {
      if (t->sim) continue;
      if (t->next_ns <= now) {
        t->next_ns = next_deadline(t->next_ns, t->period.count(), now);
        due.push_back(t);
      }
      earliest = std::min(earliest, t->next_ns);
    }
  }
  if (!due.empty()) {
    std::lock_guard token(callback_mutex_);
    CallbackScope scope(this);
    for (const auto& t : due) {
      if (!t->cancelled) run_guarded(t->callback);
    }
  }
  if (earliest == std::numeric_limits<std::int64_t>::max()) return SteadyTime::max();
  return SteadyTime(std::chrono::nanoseconds(earliest));
}

void Executor::run() {
  pthread_setname_np(pthread_self(), thread_name_.substr(0, 15).c_str());
  constexpr unsigned kHistoryMask = (1U << kSpinHistory) - 1;
  // Bit i: the i-th last idle gap was no longer than the idle spin. Starts "dense", so the
  // first exchange after start spins; kSpinHistory long gaps in a row stop the spinning.
  unsigned short_gaps = kHistoryMask;
  may_spin_.store(several_cpus_allowed(), std::memory_order_relaxed);
  SteadyTime affinity_read = std::chrono::steady_clock::now();
  auto ready = [this] { return stop_ || timers_changed_ || !tasks_.empty(); };
  for (;;) {
    const SteadyTime next_timer = fire_wall_timers();
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      if (!ready()) {
        const SteadyTime idle_since = std::chrono::steady_clock::now();
        const std::chrono::nanoseconds spin(idle_spin_ns_.load(std::memory_order_relaxed));
        const bool dense = spin.count() > 0 && (short_gaps & kHistoryMask) != 0;
        if (dense && idle_since - affinity_read > std::chrono::seconds(1)) {
          may_spin_.store(several_cpus_allowed(), std::memory_order_relaxed);
          affinity_read = idle_since;
        }
        if (dense && may_spin_.load(std::memory_order_relaxed)) {
          const std::uint64_t seen = posts_.load(std::memory_order_relaxed);
          lock.unlock();
          spin_until(std::min(next_timer, idle_since + spin), seen);
          lock.lock();
        }
        if (!ready()) {
          sleeping_ = true;
          if (next_timer == SteadyTime::max()) {
            wake_.wait(lock, ready);
          } else {
            wake_.wait_until(lock, next_timer, ready);
          }
          sleeping_ = false;
        }
        const bool short_gap = std::chrono::steady_clock::now() - idle_since <= spin;
        short_gaps = (short_gaps << 1) | (short_gap ? 1U : 0U);
      }
      if (stop_) return;
      timers_changed_ = false;
      if (tasks_.empty()) continue;  // a timer is due or was added
      task = std::move(tasks_.front());
      tasks_.pop_front();
    }
    std::lock_guard token(callback_mutex_);
    CallbackScope scope(this);
    run_guarded(task);
  }
}

}  // namespace ddc::core
