#pragma once
/// @file
/// How samples get from a DDS reader to a subscription's callback. Subscription<T> and
/// RawSubscription share it, so the hand-off is written (and tuned) once.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <utility>

#include "ddc/core/latency_trace.hpp"
#include "ddc/core/runtime/executor.hpp"

namespace ddc::core {

/// Where a node subscription's callback runs. Either way it is serialised with every other
/// callback of the node.
enum class Dispatch : std::uint8_t {
  /// On the node's executor thread (default): the callback may block or call services. The DDS
  /// thread takes the samples and hands them over; dense traffic finds the executor thread
  /// awake (its idle spin, see executor.hpp), data after a pause pays one thread wake-up.
  Executor,
  /// On the DDS thread that received the data when the node is idle, else on the executor
  /// thread. Saves the wake-up of a sleeping executor thread, which the idle spin does not
  /// avoid for sparse data (a 50 Hz stream: tens of µs each on a busy VM). The callback must be
  /// short and must not block or call a service: it holds up that DDS receive thread.
  InlineWhenIdle,
};

namespace detail {

/// Hands every sample of one DDS reader to one callback, in the order the reader delivered
/// them, never two callbacks at once.
///
/// The owner supplies `take(Sample&)`, which takes the reader's next valid sample and returns
/// false when none is left, and calls on_data() for every data notification of the reader.
///
/// - Without an executor, the DDS thread that delivers data takes and calls back.
/// - Dispatch::Executor: the DDS thread takes the samples into a queue and posts one task that
///   calls back on the executor thread. The take happens on the DDS thread because Fast DDS holds
///   the reader's mutex while it calls the listener: an executor thread that took for itself
///   would find that mutex held, sleep on it, and pay a second thread wake-up per sample (what
///   made the default dispatch 1.5-1.8x a bare Fast DDS round trip). The queue keeps the last
///   `depth` samples, as the reader's KEEP_LAST history would (dropped() counts the rest).
/// - Dispatch::InlineWhenIdle: when the executor is idle, the DDS thread takes and calls back
///   itself (after any samples still queued, so the order holds); else as Dispatch::Executor.
///
/// Locking: on_data() runs with Fast DDS's reader mutex held; the queue's mutex is taken after
/// the take returns and never held across a call into Fast DDS or a callback, so the two are
/// never locked in both orders.
template <class Sample>
class SampleDispatcher : public std::enable_shared_from_this<SampleDispatcher<Sample>> {
 public:
  using Take = std::function<bool(Sample&)>;
  using Callback = std::function<void(const Sample&)>;

  /// @param depth the most samples queued for the executor (>= 1).
  SampleDispatcher(Take take, Callback callback, Executor* executor, Dispatch dispatch, std::size_t depth)
      : take_(std::move(take)),
        callback_(std::move(callback)),
        executor_(executor),
        dispatch_(dispatch),
        depth_(depth == 0 ? 1 : depth) {}

  /// The reader's data notification (on a DDS thread, or on the thread that starts the reader).
  void on_data() {
    if (executor_ == nullptr) {
      exclusively([this] { take_and_call(); });
      return;
    }
    if (dispatch_ == Dispatch::InlineWhenIdle && executor_->try_run_inline([this] {
#if DDC_LATENCY_TRACE
          trace::handed_over_ns() = trace::now_ns();
#endif
          run_queued();
          exclusively([this] { take_and_call(); });
        })) {
      return;
    }
    exclusively([this] { take_into_queue(); });
  }

  /// Samples dropped because the executor fell more than `depth` samples behind.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  /// Runs @p take_step on one thread at a time: a thread that finds another one in it leaves
  /// its notification to that one, which runs the step again until none is left. Never blocks,
  /// so it cannot deadlock against the reader's mutex; and since one thread takes at a time,
  /// samples reach the queue (or the callback) in the reader's order.
  template <class F>
  void exclusively(F take_step) {
    if (requests_.fetch_add(1, std::memory_order_acq_rel) != 0) return;
    std::uint32_t handled = 1;
    try {
      for (;;) {
        take_step();
        const std::uint32_t left = requests_.fetch_sub(handled, std::memory_order_acq_rel) - handled;
        if (left == 0) return;
        handled = left;
      }
    } catch (...) {
      requests_.store(0, std::memory_order_release);  // the next sample starts afresh
      throw;
    }
  }

  void take_and_call() {
    Sample sample;
    while (take_(sample)) {
#if DDC_LATENCY_TRACE
      trace::handed_over_ns() = trace::now_ns();
#endif
      callback_(sample);
    }
  }

  void take_into_queue() {
    bool any = false;
    for (;;) {
      Sample sample;
      if (!take_(sample)) break;
      any = true;
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(sample));
      if (queue_.size() > depth_) {
        queue_.pop_front();
        dropped_.fetch_add(1, std::memory_order_relaxed);
      }
    }
    if (!any || scheduled_.exchange(true, std::memory_order_acq_rel)) return;
#if DDC_LATENCY_TRACE
    executor_->post([weak = this->weak_from_this(), posted = trace::now_ns()] {
      trace::handed_over_ns() = posted;
      if (auto self = weak.lock()) self->run_queued();
    });
#else
    executor_->post([weak = this->weak_from_this()] {
      if (auto self = weak.lock()) self->run_queued();
    });
#endif
  }

  /// On the executor (its thread, or a DDS thread inside try_run_inline()).
  void run_queued() {
    // Cleared before the queue is emptied: a sample queued from here on posts a new run.
    scheduled_.store(false, std::memory_order_release);
    std::deque<Sample> batch;
    {
      std::lock_guard lock(mutex_);
      batch.swap(queue_);
    }
    // One callback that throws does not lose the samples after it; the first error is
    // rethrown at the end, for the executor's error handler.
    std::exception_ptr error;
    for (const Sample& sample : batch) {
      try {
        callback_(sample);
      } catch (...) {
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
  }

  Take take_;
  Callback callback_;
  Executor* executor_;
  Dispatch dispatch_;
  std::size_t depth_;
  std::mutex mutex_;  ///< guards queue_; a leaf lock
  std::deque<Sample> queue_;
  std::atomic<bool> scheduled_{false};      ///< executor: a run_queued() is posted and not started
  std::atomic<std::uint32_t> requests_{0};  ///< notifications not yet handled by exclusively()
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace detail
}  // namespace ddc::core
