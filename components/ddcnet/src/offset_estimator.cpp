#include "ddc/ddcnet/offset_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "ddc/ddcnet/error.hpp"

namespace ddc::ddcnet {
namespace {

[[noreturn]] void fail(const char* name, double value, const char* condition) {
  std::ostringstream message;
  message << "offset: " << name << " = " << value << ": must be " << condition;
  throw DdcNetError(message.str());
}

}  // namespace

void OffsetParams::validate() const {
  if (!(std::isfinite(time_constant_s) && time_constant_s > 0))
    fail("time_constant_s", time_constant_s, "> 0");
  if (!(std::isfinite(max_offset_kmh) && max_offset_kmh >= 0))
    fail("max_offset_kmh", max_offset_kmh, ">= 0");
  if (prediction_lag_ticks < 1) fail("prediction_lag_ticks", prediction_lag_ticks, ">= 1");
  if (!(std::isfinite(ki_per_s) && ki_per_s >= 0)) fail("ki_per_s", ki_per_s, ">= 0");
  if (!(std::isfinite(max_integral_kmh) && max_integral_kmh >= 0))
    fail("max_integral_kmh", max_integral_kmh, ">= 0");
  if (!(std::isfinite(integrate_within_fraction) && integrate_within_fraction >= 0))
    fail("integrate_within_fraction", integrate_within_fraction, ">= 0");
}

OffsetEstimator::OffsetEstimator(const OffsetParams& params) : params_(params) {
  params_.validate();
  predictions_kmh_.resize(static_cast<std::size_t>(params_.prediction_lag_ticks));
}

void OffsetEstimator::reset() {
  recorded_ = 0;
  std::fill(step_disturbance_kmh_.begin(), step_disturbance_kmh_.end(), 0.0);
  disturbance_kmh_ = 0;
  integral_kmh_ = 0;
}

double OffsetEstimator::update(double measured_kmh, double target_kmh, double dt_s) {
  if (!std::isfinite(measured_kmh)) fail("measured_kmh", measured_kmh, "finite");
  if (!std::isfinite(target_kmh)) fail("target_kmh", target_kmh, "finite");
  if (!(std::isfinite(dt_s) && dt_s > 0)) fail("dt_s", dt_s, "> 0");
  const double gain = dt_s / (params_.time_constant_s + dt_s);  // backward Euler
  if (params_.per_step && horizon_ > 0) {
    // d_k from the solve k ticks ago (slot (recorded_ − k) mod N), for every k it exists for.
    const long n = horizon_;
    for (long k = 1; k <= n && k <= recorded_; ++k) {
      const auto slot = static_cast<std::size_t>((recorded_ - k) % n);
      const double predicted = step_predictions_kmh_[slot * static_cast<std::size_t>(n) +
                                                     static_cast<std::size_t>(k - 1)];
      double& d = step_disturbance_kmh_[static_cast<std::size_t>(k - 1)];
      d += gain * ((measured_kmh - predicted) - d);
      d = std::clamp(d, -params_.max_offset_kmh, params_.max_offset_kmh);
    }
    disturbance_kmh_ = step_disturbance_kmh_.front();
  }
  const long k = params_.prediction_lag_ticks;
  if (!params_.per_step && recorded_ >= k) {
    // The solve k ticks ago stored its prediction for this tick in the slot now due.
    const double predicted = predictions_kmh_[static_cast<std::size_t>(recorded_ % k)];
    const double residual = measured_kmh - predicted;
    disturbance_kmh_ += gain * (residual - disturbance_kmh_);
    disturbance_kmh_ =
        std::clamp(disturbance_kmh_, -params_.max_offset_kmh, params_.max_offset_kmh);
  }
  const double error_kmh = target_kmh - measured_kmh;
  const bool near_target = params_.integrate_within_fraction <= 0 ||
                           std::abs(error_kmh) <= params_.integrate_within_fraction * std::abs(target_kmh);
  if (params_.ki_per_s > 0 && near_target) {
    integral_kmh_ += params_.ki_per_s * (target_kmh - measured_kmh) * dt_s;
    integral_kmh_ = std::clamp(integral_kmh_, -params_.max_integral_kmh, params_.max_integral_kmh);
  }
  return offset_kmh();
}

void OffsetEstimator::record_prediction(std::span<const double> predicted_kmh) {
  if (params_.per_step) {
    if (predicted_kmh.empty()) throw DdcNetError("offset: record_prediction got no predictions");
    for (double value : predicted_kmh) {
      if (!std::isfinite(value)) fail("predicted_kmh[k]", value, "finite");
    }
    const auto n = static_cast<int>(predicted_kmh.size());
    if (n != horizon_) {  // first call, or a model with another horizon: start over
      horizon_ = n;
      step_predictions_kmh_.assign(predicted_kmh.size() * predicted_kmh.size(), 0.0);
      step_disturbance_kmh_.assign(predicted_kmh.size(), 0.0);
      step_offsets_kmh_.assign(predicted_kmh.size(), 0.0);
      recorded_ = 0;
      disturbance_kmh_ = 0;
    }
    const auto slot = static_cast<std::size_t>(recorded_ % horizon_);
    std::copy(predicted_kmh.begin(), predicted_kmh.end(),
              step_predictions_kmh_.begin() +
                  static_cast<std::ptrdiff_t>(slot * predicted_kmh.size()));
    ++recorded_;
    return;
  }
  const auto k = static_cast<std::size_t>(params_.prediction_lag_ticks);
  if (predicted_kmh.size() < k) {
    throw DdcNetError("offset: record_prediction got " + std::to_string(predicted_kmh.size()) +
                      " predictions, prediction_lag_ticks needs >= " + std::to_string(k));
  }
  const double value = predicted_kmh[k - 1];
  if (!std::isfinite(value)) fail("predicted_kmh[k-1]", value, "finite");
  predictions_kmh_[static_cast<std::size_t>(recorded_) % k] = value;
  ++recorded_;
}

std::span<const double> OffsetEstimator::offsets_kmh() {
  if (!params_.per_step) {
    scalar_offset_kmh_ = offset_kmh();
    return {&scalar_offset_kmh_, 1};
  }
  for (std::size_t k = 0; k < step_offsets_kmh_.size(); ++k) {
    step_offsets_kmh_[k] = step_disturbance_kmh_[k] - integral_kmh_;
  }
  return step_offsets_kmh_;
}

}  // namespace ddc::ddcnet
