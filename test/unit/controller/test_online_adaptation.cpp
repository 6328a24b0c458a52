// Issue 12 item 4: DdcController's fast online adaptation. Driving a plant whose gain differs
// from the one the model was trained on, the controller adapts its model every period from
// the rows it stepped through, validated on the newest rows; reset() returns to the trained
// model; the parameters are checked by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "ddc/controller/controller_params.hpp"
#include "ddc/controller/ddc_controller.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/ddcnet/adapt.hpp"
#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/train.hpp"

namespace {

using ddc::controller::AdaptParams;
using ddc::controller::DdcController;
using ddc::controller::DdcParams;
namespace control = ddc::control;
namespace ddcnet = ddc::ddcnet;

constexpr double kPeriodS = 0.2;
constexpr double kTrainedGain = 0.4;   // km/h per deg
constexpr double kChangedGain = 0.55;
constexpr double kTargetKmh = 6.0;
constexpr int kRunTicks = 100;         // 20 s

/// First-order lag (τ 1 s, 2 ticks dead time) from rest; the ankle follows the command at once.
class LagPlant {
 public:
  explicit LagPlant(double gain) : gain_(gain) {}
  control::ControlState state() const { return {speed_, accel_, ankle_, ankle_vel_}; }
  void step(double command_deg) {
    queue_.push_back(command_deg);
    const double applied = queue_.size() > 2 ? queue_[queue_.size() - 3] : 0.0;
    const double next = speed_ + kPeriodS / 1.0 * (gain_ * applied - speed_);
    accel_ = (next - speed_) / kPeriodS / 3.6;
    ankle_vel_ = (command_deg - ankle_) / kPeriodS;
    ankle_ = command_deg;
    speed_ = next;
  }

 private:
  double gain_, speed_ = 0, accel_ = 0, ankle_ = 0, ankle_vel_ = 0;
  std::vector<double> queue_;
};

/// Rows of the trained plant under random-walk commands in [0, 30] deg.
std::vector<ddcnet::StreamRow> exploration(int rows) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> step(-3.0, 3.0);
  LagPlant plant(kTrainedGain);
  std::vector<ddcnet::StreamRow> out;
  double u = 10.0;
  for (int k = 0; k < rows; ++k) {
    u = std::clamp(u + step(rng), 0.0, 30.0);
    const control::ControlState s = plant.state();
    out.push_back({k * kPeriodS, s.speed_kmh, s.accel_mps2, s.ankle_deg, s.ankle_vel_dps, u, kTargetKmh});
    plant.step(u);
  }
  return out;
}

ddcnet::Ensemble trained_model() {
  ddcnet::NetworkShape shape;
  shape.horizon = 10;
  shape.hidden = {16, 8};
  shape.state_layout = {2, 2};
  shape.state_dim = shape.state_layout.state_dim();
  shape.output_mode = ddcnet::OutputMode::kDelta;
  ddcnet::TrainOptions o;
  o.seed = 3;
  o.epochs = 60;
  return ddcnet::Ensemble(ddcnet::train(exploration(600), shape, o).model);
}

DdcParams adapting_params() {
  ddc::core::ParameterStore store("controller");
  DdcParams p = ddc::controller::declare_controller_params(store).ddc;  // the code defaults
  p.optimizer.seed = 7;
  p.adapt.enabled = true;
  return p;
}

/// Drives @p ddc on a plant of @p gain for @p ticks from rest.
void drive(DdcController& ddc, double gain, int ticks) {
  LagPlant plant(gain);
  const std::vector<double> target{kTargetKmh};
  double last = 0;
  for (int k = 0; k < ticks; ++k) {
    control::ControlContext ctx;
    ctx.time_s = k * kPeriodS;
    ctx.state = plant.state();
    ctx.target_kmh = target;
    ctx.last_command_deg = last;
    last = ddc.step(ctx);
    plant.step(last);
  }
}

TEST(DdcOnlineAdaptation, AdaptsTheModelOnAChangedPlantEveryPeriodAndResetReturnsToTheTrainedOne) {
  const ddcnet::Ensemble model = trained_model();
  DdcController ddc(model, adapting_params());
  drive(ddc, kChangedGain, kRunTicks);
  const ddc::controller::AdaptationStats& a = ddc.adaptation();
  // Updates start once a training and a held-out set exist (the first ~5 s), then one per second.
  EXPECT_GE(a.attempts, 8) << a.last;
  EXPECT_LE(a.attempts + a.skipped, 20);
  EXPECT_GE(a.accepted, 1) << a.last;
  EXPECT_FALSE(a.last.empty());
  EXPECT_FALSE(ddc.model().members() == model.members()) << "an accepted update changed the model in use";

  ddc.reset();
  EXPECT_TRUE(ddc.model().members() == model.members()) << "reset returns to the trained model";
  EXPECT_EQ(ddc.adaptation().attempts, 0);
}

TEST(DdcOnlineAdaptation, OffLeavesTheModelAsTrained) {
  const ddcnet::Ensemble model = trained_model();
  DdcParams p = adapting_params();
  p.adapt.enabled = false;
  DdcController ddc(model, p);
  drive(ddc, kChangedGain, 40);
  EXPECT_EQ(ddc.adaptation().attempts, 0);
  EXPECT_EQ(ddc.adaptation().skipped, 0);
  EXPECT_TRUE(ddc.model().members() == model.members());
}

TEST(DdcOnlineAdaptation, AnUpdateThatWouldPredictWorseIsNeverUsed) {
  const ddcnet::Ensemble model = trained_model();
  DdcParams p = adapting_params();
  p.adapt.options.learning_rate = 50.0;  // wild steps: every update predicts the held-out rows worse
  p.adapt.options.max_step_norm = 50.0;
  DdcController ddc(model, p);
  drive(ddc, kTrainedGain, kRunTicks);
  EXPECT_GE(ddc.adaptation().attempts, 8);
  EXPECT_EQ(ddc.adaptation().accepted, 0) << ddc.adaptation().last;
  EXPECT_NE(ddc.adaptation().last.find("rejected"), std::string::npos);
  EXPECT_TRUE(ddc.model().members() == model.members());
}

TEST(DdcOnlineAdaptation, BadParametersAreNamed) {
  const ddcnet::Ensemble model = trained_model();
  const auto message = [&](DdcParams p) -> std::string {
    try {
      DdcController ddc(model, p);
    } catch (const control::ControlError& e) {
      return e.what();
    }
    return "no error";
  };
  DdcParams p = adapting_params();
  p.adapt.holdout_s = 20.0;  // > window_s
  EXPECT_NE(message(p).find("ddc.adapt.window_s"), std::string::npos);
  p = adapting_params();
  p.adapt.min_known_steps = 11;  // > horizon 10
  EXPECT_NE(message(p).find("ddc.adapt.min_known_steps = 11"), std::string::npos);
  p = adapting_params();
  p.adapt.options.steps = 0;
  EXPECT_NE(message(p).find("ddc.adapt.steps = 0"), std::string::npos);
}

}  // namespace
