#pragma once
/// @file
/// dataset_recorder: the topics of a run → a session directory (DESIGN §1, §4). A thin
/// lifecycle shell around Recorder: configure validates the parameters and the root
/// directory (an unwritable root_dir fails configure, naming it), serves `~/record` and
/// subscribes; activate starts writing what the readers take and, with auto_start, starts a
/// session; deactivate closes the session and stops writing (the readers stay until cleanup,
/// so the next activate records from its first sample, with no discovery in between). metadata.yaml carries the stream's coverage (`coverage.horizon`,
/// `coverage.history_ticks` set the window rule); closing a session logs its coverage table. Publishes `recorder/status` every status_period_s while active.
///
/// Every recorded topic is taken raw (ddc/core/runtime/raw.hpp) in a recording participant of
/// its own: the CSVs come from the deserialized samples, and session.mcap (parameter `mcap`)
/// gets the same samples' bytes as they came off DDS, plus `clock` (at most one sample per
/// `mcap_clock_period_s`), `diagnostics` and every `<node>/transition_event` on the graph (found
/// through discovery, also while inactive: recorded from the next activate). The participant
/// and its readers live from configure to cleanup; samples taken while not active are dropped,
/// unremembered. Its own participant, because a participant registers each type once: a
/// raw reader of DiagnosticArray beside the node's typed diagnostics writer (or of any type a
/// node in the same container publishes) would be refused. `csv: false` writes session.mcap
/// and metadata.yaml only.
///
/// `~/record` (ddc_srvs Record): "start" (only while active), "stop", "split". A write error
/// closes the session cleanly and sets an ERROR diagnostic; the node stays active and a
/// "start" opens a new session.

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "ddc/core/runtime/node.hpp"
#include "ddc/core/runtime/raw.hpp"
#include "ddc/dataset_recorder/recorder.hpp"

namespace ddc::dataset_recorder {

class DatasetRecorderNode : public core::Node {
 public:
  DatasetRecorderNode(std::shared_ptr<core::Context> context, core::NodeOptions options);
  ~DatasetRecorderNode() override;

  CallbackReturn on_configure(State previous) override;
  CallbackReturn on_activate(State previous) override;
  CallbackReturn on_deactivate(State previous) override;
  CallbackReturn on_cleanup(State previous) override;
  CallbackReturn on_shutdown(State previous) override;
  CallbackReturn on_error(State previous) override;

 private:
  void declare_parameters();
  ddc_srvs::srv::Record_Response on_record(const ddc_srvs::srv::Record_Request& request);
  void on_write_failure(const std::string& reason);
  void publish_status();
  void report(const std::string& event);
  void stop_session();
  /// Logs the coverage table of a session being closed (Coverage::to_text), line by line.
  void log_coverage(const control::Coverage& coverage) const;
  /// Stops writing (deactivate): the status timer goes, the readers stay.
  void stop_io();
  /// Creates the recording participant and its raw readers of the fixed topics (configure).
  void open_recording_participant();
  /// Destroys the readers, then the participant (cleanup, shutdown, error).
  void close_recording_participant();
  void release();
  /// Subscribes raw to @p topic of @p type in the recording participant; @p on_sample also gets
  /// the deserialized message's conversion for the CSVs (nullptr: MCAP only).
  void record_raw(const std::string& topic, std::string_view type, const core::QosProfile& qos,
                  std::function<void(std::int64_t now, const core::RawSample&)> on_sample);
  /// Discovery (DDS thread): a `<node>/transition_event` writer appeared.
  void on_writer_discovered(const std::string& dds_topic, const std::string& type_name);
  /// Starts a session and leaves the marker that says so; returns its directory.
  std::string start_session();
  /// `<root_dir>/.recording`: present while a session of this node records. Found at activate,
  /// it means the previous process died recording (kill -9, a crash, power): the recorder
  /// resumes in a new session instead of silently recording nothing after a respawn.
  std::string marker_path() const;
  void remove_marker() const;

  // Set in configure, released in cleanup.
  std::unique_ptr<Recorder> recorder_;
  bool auto_start_ = true;
  std::chrono::nanoseconds status_period_{0};
  std::shared_ptr<core::Publisher<ddc_msgs::msg::RecorderStatus>> status_publisher_;
  std::shared_ptr<core::Service<ddc_srvs::srv::Record_Request, ddc_srvs::srv::Record_Response>> record_service_;

  // The recording participant and its readers: made in configure, released in cleanup.
  class DiscoveryListener;
  std::unique_ptr<DiscoveryListener> discovery_listener_;
  std::shared_ptr<core::Context> recording_context_;
  std::map<std::string, std::shared_ptr<core::RawSubscription>> raw_;  ///< by topic
  std::map<std::string, RawTopic> raw_topics_;                        ///< by topic
  bool write_mcap_ = true;
  std::int64_t clock_period_ns_ = 0;

  // Set in activate, cleared in deactivate (executor thread only).
  bool active_ = false;  ///< the readers' samples are written (else dropped)
  std::int64_t last_clock_ns_ = 0;
  std::shared_ptr<core::Timer> status_timer_;
  std::optional<std::string> failure_;  ///< the write error that closed the last session
  std::string resumed_from_;            ///< the session a dead predecessor left open ("" = none)
};

}  // namespace ddc::dataset_recorder
