#pragma once
/// @file
/// vehicle_can_adapter: the COMS CAN bus → `vehicle/state` (DESIGN §1, §4). A thin lifecycle
/// shell around VehicleStateTracker: configure loads the DBC and checks and validates every
/// parameter, activate opens the (receive-only) transport and starts a reader thread and the
/// stale watchdog, deactivate stops and closes them. Publishes one `vehicle/state` per valid
/// speed frame and, while the speed is stale, one with valid = false per watchdog period.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>

#include "ddc/can/transport.hpp"
#include "ddc/core/runtime/dispatch.hpp"
#include "ddc/core/runtime/node.hpp"
#include "ddc/vehicle_can_adapter/receive_transport.hpp"
#include "ddc/vehicle_can_adapter/vehicle_state_tracker.hpp"

namespace ddc::vehicle_can_adapter {

class VehicleCanAdapterNode : public core::Node {
 public:
  VehicleCanAdapterNode(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~VehicleCanAdapterNode() override;

  CallbackReturn on_configure(State previous) override;
  CallbackReturn on_activate(State previous) override;
  CallbackReturn on_deactivate(State previous) override;
  CallbackReturn on_cleanup(State previous) override;
  CallbackReturn on_shutdown(State previous) override;
  CallbackReturn on_error(State previous) override;

 private:
  /// A frame as the reader thread hands it to the node.
  struct ReceivedFrame {
    can::CanFrame frame;
    can::TransportStats transport;  ///< the transport's counters right after this frame
    std::int64_t received_ns = 0;   ///< steady clock, for the latency trace
  };
  void declare_parameters();
  void read_loop();
  /// @p transport: the transport's counters as the reader thread saw them after this frame.
  void on_frame(const can::CanFrame& frame, const can::TransportStats& transport);
  void on_watchdog();
  void report_health();
  void stop_io();
  void release();
  std::chrono::nanoseconds node_now() const { return std::chrono::nanoseconds(now_ns()); }

  // Set in configure, released in cleanup.
  std::optional<VehicleStateTracker> tracker_;
  TransportConfig transport_config_;
  double log_rate_ = 1.0;
  std::chrono::nanoseconds watchdog_period_{0};
  std::shared_ptr<core::Publisher<ddc_msgs::msg::VehicleState>> publisher_;

  // Set in activate, released in deactivate.
  std::unique_ptr<can::CanTransport> transport_;
  /// Frames from the reader thread to on_frame(), in arrival order: inline on the reader thread
  /// when the node is idle, else through the executor (Dispatch::InlineWhenIdle, which runs
  /// frames still queued first). A frame queued while the executor was busy, then the next one
  /// run inline before it, was a reordering seen under TSan: the older frame's counter then
  /// looked like a jump of almost the counter's whole range.
  std::shared_ptr<core::detail::SampleDispatcher<ReceivedFrame>> dispatcher_;
  /// The frame the reader thread hands to dispatcher_->on_data(), which takes it on that same
  /// thread (the dispatcher's take runs on the notifying thread): reader thread only, no lock.
  std::optional<ReceivedFrame> received_;
  std::thread reader_;
  std::atomic<bool> stop_reader_{false};
  bool running_ = false;  // executor thread only: frames posted after deactivate are ignored
  std::shared_ptr<core::Timer> watchdog_;
  std::shared_ptr<core::Timer> health_timer_;
  std::optional<TrackerHealth::Level> reported_level_;
  /// Executor thread only: the transport's counters as of the last frame handled (the reader
  /// thread owns the transport, so they come with each frame rather than being read across).
  can::TransportStats transport_stats_;
#if DDC_LATENCY_TRACE
  std::int64_t trace_received_ns_ = 0;  ///< when the reader thread got the frame on_frame() handles
#endif
};

}  // namespace ddc::vehicle_can_adapter
