#pragma once
// The DDS half of ddc_launch: lifecycle calls and container loads through the runtime's
// request/reply clients.

#include <map>
#include <memory>

#include "ddc/core/runtime/context.hpp"
#include "ddc/launch/supervisor.hpp"

namespace ddc::launch {

class DdsNodeControl : public NodeControl {
 public:
  /// Creates one participant per ROS_DOMAIN_ID used by a lifecycle-driven node or a container
  /// of @p description now, so that discovery is done by the time shutdown needs it.
  explicit DdsNodeControl(const LaunchDescription& description);
  ~DdsNodeControl() override;

  std::string shut_down(const Process& process, const std::string& node_name, std::chrono::milliseconds timeout) override;
  std::string load(const Process& container, const ComposableNode& node, std::chrono::milliseconds timeout) override;

 private:
  std::shared_ptr<core::Context> context_for(const Process& process);
  std::map<int, std::shared_ptr<core::Context>> contexts_;
};

}  // namespace ddc::launch
