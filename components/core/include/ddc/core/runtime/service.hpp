#pragma once
/// @file
/// Request/reply over a pair of DDS topics (rq/<service>Request, rr/<service>Reply). Req and Rep
/// are ddc_srvs types: each has a `ddc_srvs::srv::RequestId id` that the server copies from the
/// request into the reply, so a client takes only replies to its own requests.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/runtime/names.hpp"
#include "ddc/core/runtime/pubsub.hpp"

namespace ddc::core {

/// A call did not complete: no server, no reply in time, or the server went away.
class ServiceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
inline ddc_srvs::srv::RequestId make_request_id(const Guid& client, std::int64_t sequence) {
  ddc_srvs::srv::RequestId id;
  std::copy(client.guidPrefix.value, client.guidPrefix.value + 12, id.client_id().begin());
  std::copy(client.entityId.value, client.entityId.value + 4, id.client_id().begin() + 12);
  id.sequence_number(sequence);
  return id;
}
inline Guid client_guid(const ddc_srvs::srv::RequestId& id) {
  Guid guid;
  std::copy(id.client_id().begin(), id.client_id().begin() + 12, guid.guidPrefix.value);
  std::copy(id.client_id().begin() + 12, id.client_id().end(), guid.entityId.value);
  return guid;
}
inline std::string seconds_text(std::chrono::nanoseconds d) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g s", std::chrono::duration<double>(d).count());
  return text;
}
}  // namespace detail

/// Serves one service: calls @p handler for every request (through @p executor when given) and
/// writes its reply.
///
/// A request proves that the server discovered the client's request writer, but the client's
/// reply reader is announced separately and may be discovered later (seconds later when a
/// discovery packet is lost). A reply to a client whose reader is not matched yet is therefore
/// held, without blocking, and sent when that reader matches (or dropped after
/// kReplyMatchTimeout; the client then times out).
///
/// Likewise a request can be lost when it reaches the server before the server has matched the
/// client's request writer (a volatile reader drops what came before its match), so clients
/// re-send a pending request; the server recognises a repeated id and answers it again from its
/// cache of recent replies without calling the handler twice (at-most-once execution).
template <class Req, class Rep>
class Service {
 public:
  using Handler = std::function<Rep(const Req&)>;
  static constexpr std::chrono::seconds kReplyMatchTimeout{30};
  /// Recent replies kept per client for repeated requests, and clients remembered.
  static constexpr std::size_t kRepliesPerClient = 16;
  static constexpr std::size_t kClientsRemembered = 64;

  /// @param dispatch Dispatch::InlineWhenIdle answers on the DDS thread when the node is idle
  ///        (lower latency; the handler must be short and must not block).
  Service(std::shared_ptr<Context> context, const std::string& resolved_service, Handler handler,
          Executor* executor = nullptr, Dispatch dispatch = Dispatch::Executor)
      : name_(resolved_service), core_(std::make_shared<Core>()) {
    core_->handler = std::move(handler);
    std::weak_ptr<Core> weak = core_;
    core_->replies.emplace(context, dds_reply_topic(resolved_service), type_support<Rep>(), qos::kService,
                           [weak, executor](const Guid& reader) {
                             // Never write from inside a DDS listener: hand it to the executor.
                             if (executor == nullptr) {
                               if (auto c = weak.lock()) c->flush(reader);
                             } else {
                               executor->post([weak, reader] {
                                 if (auto c = weak.lock()) c->flush(reader);
                               });
                             }
                           });
    core_->requests.emplace(std::move(context), dds_request_topic(resolved_service), qos::kService,
                            [weak](const Req& request) {
                              if (auto c = weak.lock()) c->serve(request);
                            },
                            executor, dispatch);
  }
  ~Service() {
    core_->requests.reset();  // no request arrives mid-destruction
    core_->replies.reset();
  }
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  const std::string& name() const { return name_; }

 private:
  struct Core {
    void serve(const Req& request) {
      const Guid client = detail::client_guid(request.id());
      const std::int64_t sequence = request.id().sequence_number();
      Rep reply;
      if (const Rep* cached = find_cached(client, sequence)) {
        reply = *cached;  // a repeated request: answer again, do not run the handler twice
      } else {
        reply = handler(request);
        reply.id(request.id());
        remember(client, sequence, reply);
      }
      if (replies->matched_with(client)) {
        replies->write(&reply);
        return;
      }
      {
        std::lock_guard lock(mutex);
        const auto now = std::chrono::steady_clock::now();
        std::erase_if(held, [&](const Held& h) { return h.deadline < now; });
        held.push_back({client, std::move(reply), now + kReplyMatchTimeout});
      }
      // The match may have happened between the check and the push.
      if (replies->matched_with(client)) flush(client);
    }
    /// Sends the replies held for @p reader. Each held reply is taken out under the mutex by
    /// exactly one caller and written after it is released: without an executor this runs inside
    /// the writer's match listener, where Fast DDS holds the writer's mutex, so holding ours
    /// across write() would lock the two in both orders.
    void flush(const Guid& reader) {
      std::vector<Rep> ready;
      {
        std::lock_guard lock(mutex);
        for (auto it = held.begin(); it != held.end();) {
          if (it->client == reader) {
            ready.push_back(std::move(it->reply));
            it = held.erase(it);
          } else {
            ++it;
          }
        }
      }
      for (const Rep& reply : ready) replies->write(&reply);
    }
    // The reply cache is used only from serve(), which the Subscription serialises.
    const Rep* find_cached(const Guid& client, std::int64_t sequence) const {
      for (const auto& [guid, recent] : cache) {
        if (guid != client) continue;
        for (const auto& [seq, reply] : recent) {
          if (seq == sequence) return &reply;
        }
      }
      return nullptr;
    }
    void remember(const Guid& client, std::int64_t sequence, const Rep& reply) {
      auto it = std::find_if(cache.begin(), cache.end(), [&](const auto& c) { return c.first == client; });
      if (it == cache.end()) {
        if (cache.size() >= kClientsRemembered) cache.pop_front();
        cache.emplace_back(client, std::deque<std::pair<std::int64_t, Rep>>());
        it = cache.end() - 1;
      }
      if (it->second.size() >= kRepliesPerClient) it->second.pop_front();
      it->second.emplace_back(sequence, reply);
    }
    struct Held {
      Guid client;
      Rep reply;
      std::chrono::steady_clock::time_point deadline;
    };
    std::deque<std::pair<Guid, std::deque<std::pair<std::int64_t, Rep>>>> cache;
    Handler handler;
    std::mutex mutex;  // guards held; never held while calling into Fast DDS
    std::vector<Held> held;
    std::optional<detail::WriterEntity> replies;
    std::optional<Subscription<Req>> requests;
  };

  std::string name_;
  std::shared_ptr<Core> core_;
};

/// Calls one service. Thread-safe; call() blocks the calling thread, so never call a service of
/// a node from that node's own executor thread.
template <class Req, class Rep>
class Client {
 public:
  /// A request without a reply is sent again after kFirstResend, then after twice the previous
  /// interval up to kMaxResend (the server answers a repeat from its cache; see Service).
  static constexpr std::chrono::milliseconds kFirstResend{500};
  static constexpr std::chrono::milliseconds kMaxResend{4000};

  Client(std::shared_ptr<Context> context, const std::string& resolved_service)
      : name_(resolved_service),
        state_(std::make_shared<State>()),
        requests_(context, dds_request_topic(resolved_service), qos::kService) {
    std::weak_ptr<State> weak = state_;
    replies_.emplace(std::move(context), dds_reply_topic(resolved_service), type_support<Rep>(),
                     qos::kService, [weak] { if (auto s = weak.lock()) s->take(); },
                     [weak](int matched) { if (auto s = weak.lock()) s->set_matched(matched); });
    client_guid_ = replies_->guid();
    state_->guid = client_guid_;
    state_->reader = &*replies_;
    replies_->start();
  }
  ~Client() {
    replies_->stop();
    replies_.reset();
  }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& name() const { return name_; }

  /// True once a server's request reader and reply writer are both matched.
  bool service_ready() const { return requests_.matched_subscriptions() > 0 && replies_->matched() > 0; }

  /// Waits up to @p timeout for service_ready().
  bool wait_for_service(std::chrono::nanoseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!service_ready()) {
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
  }

  /// Sends @p request (its id is filled in) and waits for the reply; @p timeout covers
  /// discovery and the reply. @throws ServiceError "no server for service 'x' within 5 s",
  /// "no reply from service 'x' within 5 s" or "server of service 'x' went away".
  Rep call(Req request, std::chrono::nanoseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    if (!wait_for_service(timeout)) {
      throw ServiceError("no server for service '" + name_ + "' within " + detail::seconds_text(timeout) +
                         " (is the node running, on this ROS_DOMAIN_ID?)");
    }
    std::unique_lock lock(state_->mutex);
    const std::int64_t sequence = ++state_->last_sequence;
    request.id(detail::make_request_id(client_guid_, sequence));
    state_->pending[sequence];  // an empty slot: the reply goes here
    state_->lost = false;
    bool done = false;
    std::chrono::nanoseconds resend = kFirstResend;
    while (!done && std::chrono::steady_clock::now() < deadline) {
      lock.unlock();
      if (!requests_.publish(request)) {
        std::lock_guard erase_lock(state_->mutex);
        state_->pending.erase(sequence);
        throw ServiceError("cannot send a request to service '" + name_ + "'");
      }
      lock.lock();
      done = state_->changed.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + resend),
                                        [&] { return state_->pending[sequence].has_value() || state_->lost; });
      resend = std::min<std::chrono::nanoseconds>(2 * resend, kMaxResend);
    }
    std::optional<Rep> reply = std::move(state_->pending[sequence]);
    state_->pending.erase(sequence);
    if (reply) return std::move(*reply);
    if (done) throw ServiceError("server of service '" + name_ + "' went away before replying");
    throw ServiceError("no reply from service '" + name_ + "' within " + detail::seconds_text(timeout));
  }

 private:
  struct State {
    /// On the DDS thread delivering replies. Takes them without our mutex (Fast DDS holds the
    /// reader's mutex here already and take() locks it again; holding ours across take() would
    /// order the two both ways), then files ours under the mutex.
    void take() {
      std::vector<Rep> ours;
      eprosima::fastdds::dds::SampleInfo info;
      for (Rep reply; reader->reader().take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK; reply = Rep()) {
        if (info.valid_data && detail::client_guid(reply.id()) == guid) ours.push_back(std::move(reply));
      }
      if (ours.empty()) return;
      {
        std::lock_guard lock(mutex);
        for (Rep& reply : ours) {
          auto it = pending.find(reply.id().sequence_number());
          if (it != pending.end() && !it->second) it->second = std::move(reply);
        }
      }
      changed.notify_all();
    }
    void set_matched(int matched) {
      if (matched > 0) return;
      std::lock_guard lock(mutex);
      lost = true;
      changed.notify_all();
    }
    std::mutex mutex;
    std::condition_variable changed;
    std::int64_t last_sequence = 0;
    std::map<std::int64_t, std::optional<Rep>> pending;
    bool lost = false;  ///< every server's reply writer unmatched since the last request
    // Set before the reader's start(): take() runs only after it.
    Guid guid;
    detail::ReaderEntity* reader = nullptr;
  };

  std::string name_;
  std::shared_ptr<State> state_;
  Publisher<Req> requests_;
  std::optional<detail::ReaderEntity> replies_;
  Guid client_guid_;
};

}  // namespace ddc::core
