#pragma once
// The example talker's node class, shared by ddc_example_talker (talker.cpp) and ddc_container
// (plugin "ddc::examples::Talker"). While active it publishes a counter on `counter` at rate_hz.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/runtime/node.hpp"

namespace ddc::examples {


class Talker : public ddc::core::Node {
 public:
  Talker(std::shared_ptr<ddc::core::Context> context, ddc::core::NodeOptions options)
      : Node(std::move(context), std::move(options)) {
    using ddc::core::ParameterSpec;
    declare<double>(ParameterSpec("rate_hz", "publish rate [Hz], applied at activate").range(0.1, 1000.0), 2.0);
    declare<std::string>(ParameterSpec("prefix", "text before the count in each message"), "hello");
    declare<std::string>(ParameterSpec("topic", "topic of the counter").read_only_value(), "counter");
    declare<std::int64_t>(ParameterSpec("configure_delay_ms", "simulated device start-up time in on_configure [ms]")
                              .integer_range_of(0, 60000),
                          0);
    on_set_ = add_on_set_parameters_callback([](const std::vector<ddc::core::Parameter>& changes) {
      for (const auto& p : changes) {
        const auto* text = std::get_if<std::string>(&p.value);
        if (p.name == "prefix" && text != nullptr && text->empty()) {
          return ddc::core::SetResult{false, "prefix must not be empty"};
        }
      }
      return ddc::core::SetResult{true, ""};
    });
  }

  CallbackReturn on_configure(State) override {
    if (const std::int64_t delay_ms = get<std::int64_t>("configure_delay_ms"); delay_ms > 0) {
      log().info("configure: simulated start-up of " + std::to_string(delay_ms) + " ms");
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    }
    publisher_ = create_publisher<ddc_msgs::msg::Counter>(get<std::string>("topic"), ddc::core::qos::kCommand);
    count_ = 0;
    return CallbackReturn::Success;
  }

  CallbackReturn on_activate(State) override {
    const auto period = std::chrono::duration<double>(1.0 / get<double>("rate_hz"));
    timer_ = create_timer(std::chrono::duration_cast<std::chrono::nanoseconds>(period), [this] { tick(); });
    set_diagnostic(ddc::core::DiagnosticLevel::Ok, "publishing");
    return CallbackReturn::Success;
  }

  CallbackReturn on_deactivate(State) override {
    timer_.reset();
    set_diagnostic(ddc::core::DiagnosticLevel::Ok, "idle");
    return CallbackReturn::Success;
  }

  CallbackReturn on_cleanup(State) override {
    publisher_.reset();
    return CallbackReturn::Success;
  }

  CallbackReturn on_shutdown(State) override {
    timer_.reset();
    publisher_.reset();
    return CallbackReturn::Success;
  }

 private:
  void tick() {
    ddc_msgs::msg::Counter message;
    message.stamp(now());
    message.count(++count_);
    message.text(get<std::string>("prefix") + " " + std::to_string(count_));
    publisher_->publish(message);
  }

  ddc::core::CallbackHandle on_set_;
  std::shared_ptr<ddc::core::Publisher<ddc_msgs::msg::Counter>> publisher_;
  std::shared_ptr<ddc::core::Timer> timer_;
  std::uint64_t count_ = 0;
};

}  // namespace ddc::examples
