#include "ddc/core/runtime/executor.hpp"

#include <algorithm>
#include <exception>
#include <future>

#include <pthread.h>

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
std::int64_t next_deadline(std::int64_t deadline, std::int64_t period, std::int64_t now) {
  deadline += period;
  if (deadline <= now) deadline += ((now - deadline) / period + 1) * period;
  return deadline;
}
}  // namespace

Executor::Executor(std::string thread_name) : thread_name_(std::move(thread_name)) {}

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
  {
    std::lock_guard lock(mutex_);
    if (stop_) return;
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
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
  for (;;) {
    const SteadyTime next_timer = fire_wall_timers();
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      auto ready = [this] { return stop_ || timers_changed_ || !tasks_.empty(); };
      if (next_timer == SteadyTime::max()) {
        wake_.wait(lock, ready);
      } else {
        wake_.wait_until(lock, next_timer, ready);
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
