#pragma once
/// @file
/// RAII DataWriter/DataReader in a Context, with match tracking. The typed Publisher,
/// Subscription, Service and Client are built on these.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Guid.h>

#include "ddc/core/runtime/context.hpp"
#include "ddc/core/runtime/qos.hpp"

namespace ddc::core {

/// A 16-byte GUID (participant prefix + entity id) as the RequestId client_id carries it.
using Guid = eprosima::fastrtps::rtps::GUID_t;

namespace detail {

class WriterEntity {
 public:
  /// @param on_reader_matched called on a DDS thread with the GUID of each newly matched reader.
  /// @throws DdsError when the writer cannot be created.
  WriterEntity(std::shared_ptr<Context> context, const std::string& dds_topic,
               eprosima::fastdds::dds::TypeSupport type, const QosProfile& qos,
               std::function<void(const Guid&)> on_reader_matched = {});
  ~WriterEntity();
  WriterEntity(const WriterEntity&) = delete;
  WriterEntity& operator=(const WriterEntity&) = delete;

  /// False when DDS refused the sample (e.g. it could not be serialized).
  bool write(const void* sample);
  const std::string& topic_name() const { return topic_name_; }
  /// Number of matched readers.
  int matched() const;
  /// True when the reader with @p reader_guid is matched.
  bool matched_with(const Guid& reader_guid) const;

 private:
  class Listener;
  std::shared_ptr<Context> context_;
  std::string topic_name_;
  std::shared_ptr<eprosima::fastdds::dds::Topic> topic_;
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

class ReaderEntity {
 public:
  /// @param on_data called on a DDS thread whenever samples may be available, from start() on.
  /// @param on_match called on a DDS thread with the new number of matched writers.
  /// @throws DdsError when the reader cannot be created.
  ReaderEntity(std::shared_ptr<Context> context, const std::string& dds_topic,
               eprosima::fastdds::dds::TypeSupport type, const QosProfile& qos,
               std::function<void()> on_data, std::function<void(int)> on_match = {});
  ~ReaderEntity();
  ReaderEntity(const ReaderEntity&) = delete;
  ReaderEntity& operator=(const ReaderEntity&) = delete;

  /// Lets data notifications through, and calls on_data once on this thread for samples that
  /// arrived before (a transient-local sample can arrive while the reader is being created,
  /// before the owner could take it). Call once, when on_data can run.
  void start();
  /// Stops data notifications and waits for one running on another thread; on_data does not
  /// run after this returns. Call before destroying what on_data uses; not from on_data.
  void stop();

  eprosima::fastdds::dds::DataReader& reader() { return *reader_; }
  const std::string& topic_name() const { return topic_name_; }
  Guid guid() const;
  /// Number of matched writers.
  int matched() const;

 private:
  class Listener;
  std::shared_ptr<Context> context_;
  std::string topic_name_;
  std::shared_ptr<eprosima::fastdds::dds::Topic> topic_;
  std::unique_ptr<Listener> listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace detail
}  // namespace ddc::core
