// ControlLoop: the controller node's per-tick logic without DDS — modes and their switching,
// the cold start, the release on faults, re-arming and the model hot swap (components/controller).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ddc/control/pid1.hpp"
#include "ddc/control/pid2.hpp"
#include "ddc/control/scheduled_explorer.hpp"
#include "ddc/control/state_estimator.hpp"
#include "ddc/controller/control_loop.hpp"
#include "ddc/core/parameters.hpp"
#include "ddc/ddcnet/model.hpp"

namespace {

using ddc::controller::ControlLoop;
using ddc::controller::ControllerParams;
using ddc::controller::Fault;
using ddc::controller::LoopEvent;
using ddc::controller::Mode;
using ddc::controller::SafetyParams;
using ddc::controller::ScheduledModeParams;
using ddc::controller::TargetProfile;
using ddc::controller::TickResult;
namespace control = ddc::control;
namespace ddcnet = ddc::ddcnet;

constexpr double kPeriodS = 0.2;        // control_rate_hz 5
constexpr double kSafetyPeriodS = 0.02; // safety_rate_hz 50
constexpr int kSafetyPerTick = 10;
constexpr double kStaleS = 0.3;
constexpr double kRateDps = 200.0;
constexpr double kUMin = 0.0;
constexpr double kTargetKmh = 10.0;
constexpr double kAnkleDeg = 15.0;
constexpr int kHorizon = 5;
constexpr double kTimeEps = 1e-9;

ControllerParams controller_params() {
  ddc::core::ParameterStore store("controller");
  return ddc::controller::declare_controller_params(store);  // the code defaults
}

SafetyParams safety_params(bool arm_on_activate = false) {
  SafetyParams p;
  p.stale_timeout_s = kStaleS;
  p.joint_state_timeout_s = kStaleS;
  p.release_rate_dps = kRateDps;
  p.arm_on_activate = arm_on_activate;
  return p;
}

ddcnet::Model make_model(std::uint64_t seed) {
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.state_dim = 4;
  shape.hidden = {8, 6};
  ddcnet::Standardization st;
  st.state_mean = Eigen::VectorXd::Constant(4, 1.0);
  st.state_std = Eigen::VectorXd::LinSpaced(4, 2.0, 5.0);
  st.command_mean = 20.0;
  st.command_std = 10.0;
  st.output_mean = 6.0;
  st.output_std = 4.0;
  return ddcnet::Model(shape, st, ddcnet::initial_params(shape, seed));
}

/// Time of safety step j (0.02 s each), exact multiples so ticks line up.
double at(int j) { return j * kSafetyPeriodS; }

/// A loop in @p mode with a constant target, started at t = 0.
ControlLoop make_loop(Mode mode, bool arm_on_activate = false,
                      const std::optional<ddcnet::Model>& model = std::nullopt,
                      ControlLoop::Stopwatch stopwatch = {}) {
  std::optional<ddcnet::Ensemble> ensemble;
  if (model) ensemble.emplace(*model);
  ControlLoop loop(controller_params(), safety_params(arm_on_activate), ensemble, std::move(stopwatch));
  loop.set_initial_mode(mode);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  return loop;
}

void feed(ControlLoop& loop, double t, double speed_kmh, bool valid = true) {
  loop.on_vehicle_state(t, t, speed_kmh, valid);
  loop.on_joint_state(t, t, kAnkleDeg);
}

/// Runs safety steps from..to (inclusive) with fresh data at each while @p feeding, a control
/// tick every kSafetyPerTick steps; returns every command sent, with its time.
struct Sent {
  double t;
  double command_deg;
  bool from_tick;
};
std::vector<Sent> run(ControlLoop& loop, int from, int to, bool feeding, double speed_kmh = 0.0) {
  std::vector<Sent> sent;
  for (int j = from; j <= to; ++j) {
    const double t = at(j);
    if (feeding) feed(loop, t, speed_kmh);
    if (const auto c = loop.safety_tick(t)) sent.push_back({t, *c, false});
    if (j % kSafetyPerTick == 0) sent.push_back({t, loop.tick(t).command_deg, true});
  }
  return sent;
}

bool has_event(const std::vector<LoopEvent>& events, LoopEvent::Kind kind, const std::string& text) {
  for (const LoopEvent& e : events) {
    if (e.kind == kind && e.text.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(ControlLoop, ModeNamesRoundTrip) {
  for (Mode m : {Mode::kIdle, Mode::kRandom, Mode::kPid1, Mode::kPid2, Mode::kDdc, Mode::kScheduled, Mode::kSpc, Mode::kDeepc, Mode::kActive}) {
    EXPECT_EQ(ddc::controller::parse_mode(ddc::controller::mode_name(m)), m);
  }
  EXPECT_EQ(ddc::controller::parse_mode("pid3"), std::nullopt);
}

TEST(ControlLoop, ColdStartCommandsOnlyUMinUntilRearmedEvenWithValidData) {
  ControlLoop loop = make_loop(Mode::kPid1);
  for (const Sent& s : run(loop, 1, 100, /*feeding=*/true)) {
    EXPECT_EQ(s.command_deg, kUMin) << "t = " << s.t;
  }
  EXPECT_FALSE(loop.armed());
  EXPECT_FALSE(loop.faults().any()) << loop.describe_faults();
  ASSERT_EQ(loop.rearm(at(100)), std::nullopt);
  feed(loop, at(110), 0.0);
  const TickResult r = loop.tick(at(110));
  EXPECT_TRUE(r.stepped);
  EXPECT_GT(r.command_deg, kUMin) << "pid1 presses when below the target";
}

TEST(ControlLoop, ArmOnActivateStepsAtTheFirstTickWithFreshData) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  EXPECT_FALSE(loop.tick(at(10)).stepped) << "no data yet";
  feed(loop, at(20), 0.0);
  EXPECT_TRUE(loop.tick(at(20)).stepped);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kArmed, "arm_on_activate"));
}

TEST(ControlLoop, RunsTheSameControlPathAsTheExperiment) {
  // ddc_experiment's run_episode: StateEstimator at each tick, then Controller::step with the
  // previous command; the node measures dt between its ticks.
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  control::Pid1 reference(controller_params().pid1);
  control::StateEstimator estimator;
  double last_command = kUMin;
  std::optional<double> last_t;
  for (int k = 1; k <= 25; ++k) {
    const double t = k * kPeriodS;
    const double speed = 0.3 * k;
    const double ankle = 12.0 + 0.5 * k;
    loop.on_vehicle_state(t, t, speed, true);
    loop.on_joint_state(t, t, ankle);
    const TickResult r = loop.tick(t);
    ASSERT_TRUE(r.stepped);

    control::ControlContext ctx;
    ctx.time_s = t;
    ctx.state = estimator.update(speed, ankle, last_t ? t - *last_t : kPeriodS);
    const double target = kTargetKmh;
    ctx.target_kmh = std::span<const double>(&target, 1);
    ctx.last_command_deg = last_command;
    const double expected = reference.step(ctx);
    EXPECT_DOUBLE_EQ(r.command_deg, expected) << "tick " << k;
    EXPECT_DOUBLE_EQ(r.speed_kmh, speed);
    last_command = expected;
    last_t = t;
  }
}

TEST(ControlLoop, StaleVehicleStateReleasesWithARampThatReachesUMinInTime) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  constexpr int kLastSample = 50;  // t = 1.0 s
  run(loop, 1, kLastSample, /*feeding=*/true);
  ASSERT_TRUE(loop.armed());
  const double pressed = loop.last_command_deg();
  ASSERT_GT(pressed, 10.0) << "pid1 should be pressing by now";
  loop.take_events();

  // vehicle/state stops; joint_state goes on.
  std::optional<double> released_at;
  std::optional<double> reached_at;
  double from = 0;  // the command when the fault was seen (ticks went on until then)
  for (int j = kLastSample + 1; j <= 150; ++j) {
    const double t = at(j);
    loop.on_joint_state(t, t, kAnkleDeg);
    const std::optional<double> c = loop.safety_tick(t);
    if (!released_at && !loop.armed()) {
      released_at = t;
      ASSERT_TRUE(c) << "the safety tick that detects the fault sends the ramp's first value";
      from = *c;
      EXPECT_GE(from, pressed);
    }
    if (released_at && !reached_at) {
      ASSERT_TRUE(c) << "ramp values go out at every safety tick, t = " << t;
      EXPECT_NEAR(*c, std::max(kUMin, from - kRateDps * (t - *released_at)), 1e-9) << "t = " << t;
      if (*c == kUMin) reached_at = t;
    }
    if (j % kSafetyPerTick == 0) {
      const TickResult r = loop.tick(t);
      if (released_at) {
        EXPECT_FALSE(r.stepped);
        EXPECT_LE(r.command_deg, from);
      }
    }
  }
  ASSERT_TRUE(released_at);
  ASSERT_TRUE(reached_at);
  const double last_sample_s = at(kLastSample);
  EXPECT_GT(*released_at, last_sample_s + kStaleS - kTimeEps) << "not before the timeout";
  EXPECT_LE(*released_at, last_sample_s + kStaleS + kSafetyPeriodS + kTimeEps) << "within one safety period of it";
  EXPECT_LE(*reached_at, *released_at + (from - kUMin) / kRateDps + kSafetyPeriodS + kTimeEps);
  EXPECT_TRUE(loop.faults().has(Fault::kVehicleStateStale));
  const auto events = loop.take_events();
  EXPECT_TRUE(has_event(events, LoopEvent::Kind::kReleased, "vehicle/state stale"));
  EXPECT_TRUE(has_event(events, LoopEvent::Kind::kFault, "vehicle/state stale"));
}

TEST(ControlLoop, StaysReleasedAfterDataResumesUntilRearmThenStartsAfresh) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  run(loop, 1, 250, /*feeding=*/true);  // 5 s below the target: the integral has grown
  const double wound_up = loop.last_command_deg();
  run(loop, 251, 300, /*feeding=*/false);
  ASSERT_FALSE(loop.armed());
  for (const Sent& s : run(loop, 301, 400, /*feeding=*/true)) {
    EXPECT_EQ(s.command_deg, kUMin) << "still released at t = " << s.t;
  }
  EXPECT_FALSE(loop.faults().any()) << loop.describe_faults();
  ASSERT_EQ(loop.rearm(at(400)), std::nullopt);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kArmed, "re-armed in mode pid1"));

  // The first tick after the re-arm is a fresh PID1's first tick: no integral carried over.
  feed(loop, at(410), 0.0);
  const TickResult r = loop.tick(at(410));
  ASSERT_TRUE(r.stepped);
  control::Pid1 fresh(controller_params().pid1);
  control::ControlContext ctx;
  ctx.time_s = at(410);
  ctx.state = control::ControlState{0.0, 0.0, kAnkleDeg, 0.0};
  const double target = kTargetKmh;
  ctx.target_kmh = std::span<const double>(&target, 1);
  ctx.last_command_deg = kUMin;
  EXPECT_DOUBLE_EQ(r.command_deg, fresh.step(ctx));
  EXPECT_LT(r.command_deg, wound_up);
}

TEST(ControlLoop, InvalidVehicleStateReleasesAtOnce) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  run(loop, 1, 30, /*feeding=*/true);
  const double pressed = loop.last_command_deg();
  loop.on_vehicle_state(at(31), at(31), 5.0, /*valid=*/false);
  EXPECT_FALSE(loop.armed()) << "released on the sample, not at the next check";
  EXPECT_TRUE(loop.faults().has(Fault::kVehicleStateInvalid));
  const auto first = loop.safety_tick(at(31));
  ASSERT_TRUE(first);
  EXPECT_DOUBLE_EQ(*first, pressed);
  const auto next = loop.safety_tick(at(32));
  ASSERT_TRUE(next);
  EXPECT_NEAR(*next, std::max(kUMin, pressed - kRateDps * kSafetyPeriodS), 1e-9);
}

TEST(ControlLoop, EStopReleasesAndLatchesUntilRearm) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  run(loop, 1, 30, /*feeding=*/true);
  loop.e_stop(at(30));
  EXPECT_FALSE(loop.armed());
  const std::vector<Sent> sent = run(loop, 31, 100, /*feeding=*/true);
  EXPECT_EQ(sent.back().command_deg, kUMin);
  EXPECT_TRUE(loop.faults().has(Fault::kEStop));
  EXPECT_EQ(loop.rearm(at(100)), std::nullopt);
  EXPECT_TRUE(loop.armed());
}

TEST(ControlLoop, RearmIsRefusedWhileTheStreamIsStale) {
  ControlLoop loop = make_loop(Mode::kPid1);
  feed(loop, at(1), 0.0);
  loop.tick(at(40));
  const auto refusal = loop.rearm(at(40));
  ASSERT_TRUE(refusal);
  EXPECT_NE(refusal->find("vehicle/state stale"), std::string::npos) << *refusal;
  EXPECT_FALSE(loop.armed());
}

TEST(ControlLoop, DdcIsRefusedWithoutAModelAndAcceptedWithOne) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  const auto refusal = loop.switch_refusal(Mode::kDdc);
  ASSERT_TRUE(refusal);
  EXPECT_NE(refusal->find("no model loaded"), std::string::npos);
  EXPECT_THROW(loop.set_mode(Mode::kDdc, 0.1), control::ControlError);
  EXPECT_EQ(loop.mode(), Mode::kPid1);

  loop.set_model(make_model(3));
  EXPECT_EQ(loop.switch_refusal(Mode::kDdc), std::nullopt);
  loop.set_mode(Mode::kDdc, 0.1);
  EXPECT_EQ(loop.mode(), Mode::kDdc);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kModeSwitched, "mode pid1 -> ddc"));
  feed(loop, at(10), 2.0);
  const TickResult r = loop.tick(at(10));
  ASSERT_TRUE(r.stepped);
  EXPECT_EQ(r.mode, Mode::kDdc);
  EXPECT_EQ(r.predicted_kmh.size(), static_cast<std::size_t>(kHorizon));
}

TEST(ControlLoop, DdcModeWithoutAModelIsAFaultUntilOneArrives) {
  std::int64_t fake_ns = 0;
  ControlLoop loop = make_loop(Mode::kDdc, /*arm_on_activate=*/true, std::nullopt, [&fake_ns] {
    return fake_ns += 1500;  // each reading 1.5 µs after the previous one
  });
  feed(loop, at(10), 0.0);
  EXPECT_FALSE(loop.tick(at(10)).stepped);
  EXPECT_TRUE(loop.faults().has(Fault::kNoModel));
  EXPECT_FALSE(loop.armed());
  EXPECT_TRUE(loop.rearm(at(10))) << "refused while no model";

  loop.set_model(make_model(4));
  feed(loop, at(20), 0.0);
  ASSERT_EQ(loop.rearm(at(20)), std::nullopt);
  const TickResult r = loop.tick(at(20));
  ASSERT_TRUE(r.stepped);
  EXPECT_EQ(r.predicted_kmh.size(), static_cast<std::size_t>(kHorizon));
  EXPECT_DOUBLE_EQ(r.solve_time_us, 1.5) << "the stopwatch is read just around step()";
  EXPECT_GE(r.command_deg, controller_params().u_min_deg);
  EXPECT_LE(r.command_deg, controller_params().u_max_deg);
}

TEST(ControlLoop, ABadModelIsRejectedAndTheOldOneKept) {
  ControlLoop loop = make_loop(Mode::kDdc, /*arm_on_activate=*/true, make_model(5));
  ddcnet::NetworkShape shape;
  shape.horizon = kHorizon;
  shape.state_dim = 6;  // 4 + 2 history values the layout does not declare
  shape.hidden = {4};
  ddcnet::Standardization st;
  st.state_mean = Eigen::VectorXd::Zero(6);
  st.state_std = Eigen::VectorXd::Ones(6);
  const ddcnet::Model bad(shape, st, ddcnet::initial_params(shape, 1));
  EXPECT_THROW(loop.set_model(bad), control::ControlError);
  feed(loop, at(10), 0.0);
  const TickResult r = loop.tick(at(10));
  EXPECT_TRUE(r.stepped);
  EXPECT_EQ(r.predicted_kmh.size(), static_cast<std::size_t>(kHorizon));
}

TEST(ControlLoop, SwitchingResetsTheNewController) {
  ControlLoop loop = make_loop(Mode::kPid2, /*arm_on_activate=*/true);
  run(loop, 1, 100, /*feeding=*/true);  // pid2 integrates its increments
  loop.set_mode(Mode::kPid1, at(100));
  run(loop, 101, 120, /*feeding=*/true);
  loop.set_mode(Mode::kPid2, at(120));
  feed(loop, at(130), 0.0);
  const TickResult r = loop.tick(at(130));
  ASSERT_TRUE(r.stepped);
  control::Pid2 fresh(controller_params().pid2);
  control::ControlContext ctx;
  ctx.time_s = at(130);
  ctx.state = control::ControlState{0.0, 0.0, kAnkleDeg, 0.0};
  const double target = kTargetKmh;
  ctx.target_kmh = std::span<const double>(&target, 1);
  ctx.last_command_deg = 0.0;
  EXPECT_DOUBLE_EQ(r.command_deg, fresh.step(ctx)) << "pid2 starts from initial_deg again";
}

TEST(ControlLoop, IdleRampsThePedalOffAndStaysAtUMin) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  run(loop, 1, 50, /*feeding=*/true);
  const double pressed = loop.last_command_deg();
  ASSERT_GT(pressed, kUMin);
  loop.set_mode(Mode::kIdle, at(50));
  const auto first = loop.safety_tick(at(51));
  ASSERT_TRUE(first);
  EXPECT_NEAR(*first, std::max(kUMin, pressed - kRateDps * kSafetyPeriodS), 1e-9);
  const std::vector<Sent> sent = run(loop, 52, 100, /*feeding=*/true);
  EXPECT_EQ(sent.back().command_deg, kUMin);
  EXPECT_TRUE(loop.armed()) << "idle is not a fault";
  EXPECT_FALSE(loop.tick(at(110)).stepped);
}

TEST(ControlLoop, TheTargetIsTheProfileAtTheTickTheCommandTakesEffect) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  const std::vector<double> ramp = {0.0, 10.0, 10.0};  // 1 km/h per s from t = 1 s
  loop.set_target(TargetProfile::from_message(2, ramp, 1.0, 0.0, 20.0));
  feed(loop, at(150), 0.0);
  EXPECT_NEAR(loop.tick(at(150)).target_kmh, 2.0 + kPeriodS, 1e-9) << "at t + 0.2 s = 3.2 s";
}

// --- mode scheduled ------------------------------------------------------------------------

constexpr double kScheduleBudgetS = 12.0;  // 60 steps at 5 Hz

/// The shipped levels with short dwells and budget, so a test sees many segments and the end.
ScheduledModeParams short_schedule() {
  ScheduledModeParams p;
  p.schedule.dwell_min_s = 1.0;
  p.schedule.dwell_max_s = 2.0;
  p.schedule.dwell_per_kmh_s = 0.1;
  p.schedule.rest_s = 1.0;
  p.schedule.budget_s = kScheduleBudgetS;
  p.schedule.seed = 3;
  return p;
}

ControlLoop make_scheduled_loop(const ScheduledModeParams& scheduled = short_schedule()) {
  ControlLoop loop(controller_params(), safety_params(/*arm_on_activate=*/true), std::nullopt, {}, scheduled);
  loop.set_initial_mode(Mode::kScheduled);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  return loop;
}

control::ScheduledExplorer reference_explorer(const ScheduledModeParams& scheduled = short_schedule()) {
  return control::ScheduledExplorer(ddc::controller::scheduled_explorer_params(controller_params().random, scheduled));
}

/// The segment's target at @p elapsed_s, straight from make_target_schedule.
double schedule_target(const std::vector<control::TargetSegment>& segments, double elapsed_s) {
  for (const control::TargetSegment& s : segments) {
    if (elapsed_s >= s.start_s && elapsed_s < s.end_s) return s.target_kmh;
  }
  return segments.back().target_kmh;
}

/// Drives a scheduled loop and a standalone explorer with the same inputs from tick @p first
/// (t = first · 0.2 s, the schedule's first step) for @p ticks ticks; expects the same
/// command and the schedule's target at every tick.
void expect_follows_schedule(ControlLoop& loop, int first, int ticks) {
  const ScheduledModeParams scheduled = short_schedule();
  control::ScheduledExplorer reference = reference_explorer(scheduled);
  const std::vector<control::TargetSegment> segments = control::make_target_schedule(scheduled.schedule);
  control::StateEstimator estimator;
  double last_command = loop.last_command_deg();
  std::optional<double> last_t;
  const double t_first = first * kPeriodS;  // a stored product: t - t_first is exact at k = first
  for (int k = first; k < first + ticks; ++k) {
    const double t = k * kPeriodS;
    const double speed = 4.0 + 3.0 * std::sin(0.05 * k);
    const double ankle = 12.0 + 0.2 * (k % 17);
    loop.on_vehicle_state(t, t, speed, true);
    loop.on_joint_state(t, t, ankle);
    const TickResult r = loop.tick(t);
    ASSERT_TRUE(r.stepped) << "tick " << k;
    ASSERT_EQ(r.mode, Mode::kScheduled);

    control::ControlContext ctx;
    ctx.time_s = t;
    ctx.state = estimator.update(speed, ankle, last_t ? t - *last_t : kPeriodS);
    const double ignored_target = kTargetKmh;  // the schedule is the target
    ctx.target_kmh = std::span<const double>(&ignored_target, 1);
    ctx.last_command_deg = last_command;
    const double expected = reference.step(ctx);
    EXPECT_DOUBLE_EQ(r.command_deg, expected) << "tick " << k;
    const double elapsed = t - t_first;
    EXPECT_DOUBLE_EQ(r.target_kmh, schedule_target(segments, elapsed)) << "elapsed " << elapsed << " s";
    EXPECT_DOUBLE_EQ(r.target_kmh, reference.current_target_kmh());
    last_command = expected;
    last_t = t;
  }
}

TEST(ControlLoop, ScheduledFollowsTheScheduleWithTheRandomRuleThenGoesIdleAfterTheBudget) {
  const ScheduledModeParams scheduled = short_schedule();
  const std::vector<control::TargetSegment> segments = control::make_target_schedule(scheduled.schedule);
  ASSERT_GE(segments.size(), 6u) << "a meaningful schedule: standstill and levels";
  ControlLoop loop = make_scheduled_loop();
  constexpr int kSteps = static_cast<int>(kScheduleBudgetS / kPeriodS);  // 60
  expect_follows_schedule(loop, 1, kSteps);
  std::set<double> seen;
  for (const control::TargetSegment& s : segments) seen.insert(s.target_kmh);
  EXPECT_TRUE(seen.count(0.0)) << "standstill is visited";
  EXPECT_GE(seen.size(), 3u);
  EXPECT_FALSE(has_event(loop.take_events(), LoopEvent::Kind::kScheduleDone, "")) << "not before the budget";
  const double pressed = loop.last_command_deg();
  ASSERT_GT(pressed, kUMin) << "the rule should be pressing somewhere in the schedule";

  // Tick 61: 12 s after the first step, the budget is over: idle, released through the ramp.
  const double t_end = (1 + kSteps) * kPeriodS;
  feed(loop, t_end, 3.0);
  const TickResult done = loop.tick(t_end);
  EXPECT_FALSE(done.stepped);
  EXPECT_EQ(done.mode, Mode::kIdle);
  EXPECT_EQ(loop.mode(), Mode::kIdle);
  EXPECT_DOUBLE_EQ(done.command_deg, pressed) << "the ramp starts from the last command";
  EXPECT_DOUBLE_EQ(done.target_kmh, kTargetKmh) << "idle reports the profile again";
  const auto events = loop.take_events();
  EXPECT_TRUE(has_event(events, LoopEvent::Kind::kScheduleDone, "scheduled exploration: budget of 12 s done"));
  EXPECT_TRUE(loop.armed()) << "going idle is not a fault";
  const auto first_ramp = loop.safety_tick(t_end + kSafetyPeriodS);
  ASSERT_TRUE(first_ramp);
  EXPECT_NEAR(*first_ramp, std::max(kUMin, pressed - kRateDps * kSafetyPeriodS), 1e-9);

  // Later ticks: released and idle, and the event came once.
  const int j0 = static_cast<int>(std::lround(t_end / kSafetyPeriodS)) + 2;
  const std::vector<Sent> sent = run(loop, j0, j0 + 100, /*feeding=*/true, 3.0);
  EXPECT_EQ(sent.back().command_deg, kUMin);
  const TickResult later = loop.tick(at(j0 + 110));
  EXPECT_FALSE(later.stepped);
  EXPECT_EQ(later.mode, Mode::kIdle);
  EXPECT_FALSE(has_event(loop.take_events(), LoopEvent::Kind::kScheduleDone, "")) << "logged once";
}

TEST(ControlLoop, ScheduledBeforeItsFirstStepReportsTheFirstSegment) {
  ControlLoop loop = make_scheduled_loop();
  const std::vector<control::TargetSegment> segments = control::make_target_schedule(short_schedule().schedule);
  const TickResult r = loop.tick(at(10));  // no data yet: not armed, not stepped
  EXPECT_FALSE(r.stepped);
  EXPECT_EQ(r.mode, Mode::kScheduled);
  EXPECT_DOUBLE_EQ(r.target_kmh, segments.front().target_kmh);
  EXPECT_EQ(loop.schedule_elapsed_s(at(10)), std::nullopt) << "the schedule clock starts at the first step";
}

TEST(ControlLoop, EnteringScheduledStartsTheScheduleAtTheFirstTick) {
  ControlLoop scheduled_loop(controller_params(), safety_params(true), std::nullopt, {}, short_schedule());
  scheduled_loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  scheduled_loop.start(0.0);
  run(scheduled_loop, 1, 100, /*feeding=*/true, 2.0);  // idle: nothing stepped
  scheduled_loop.set_mode(Mode::kScheduled, at(100));
  expect_follows_schedule(scheduled_loop, 11, 20);  // the first step at t = 2.2 s is elapsed 0

  // Switching away and back restarts the schedule from its start.
  scheduled_loop.set_mode(Mode::kPid1, at(310));
  run(scheduled_loop, 311, 400, /*feeding=*/true, 2.0);
  scheduled_loop.set_mode(Mode::kScheduled, at(400));
  expect_follows_schedule(scheduled_loop, 41, 10);
}

TEST(ControlLoop, ScheduledIsReleasedByTheSafetySupervisorAndRestartsAfterTheRearm) {
  ControlLoop loop = make_scheduled_loop();
  expect_follows_schedule(loop, 1, 25);  // t = 0.2 .. 5.0 s
  const double pressed = loop.last_command_deg();
  ASSERT_GT(pressed, kUMin);

  // vehicle/state stops: released at the stale timeout, the ramp runs, nothing is stepped.
  std::optional<double> released_at;
  for (int j = 251; j <= 300; ++j) {
    const double t = at(j);
    loop.on_joint_state(t, t, kAnkleDeg);
    const auto c = loop.safety_tick(t);
    if (!released_at && !loop.armed()) {
      released_at = t;
      ASSERT_TRUE(c);
    }
    if (j % kSafetyPerTick == 0) {
      const TickResult r = loop.tick(t);
      if (released_at) {
        EXPECT_FALSE(r.stepped) << "t = " << t;
      }
    }
  }
  ASSERT_TRUE(released_at);
  EXPECT_TRUE(loop.faults().has(Fault::kVehicleStateStale));
  EXPECT_EQ(loop.last_command_deg(), kUMin);
  EXPECT_EQ(loop.mode(), Mode::kScheduled) << "a fault releases; it does not change the mode";

  // Data again, re-armed: a fresh schedule from its first segment.
  run(loop, 301, 350, /*feeding=*/true);
  ASSERT_EQ(loop.rearm(at(350)), std::nullopt);
  expect_follows_schedule(loop, 36, 10);

  // The e-stop releases too.
  loop.e_stop(46 * kPeriodS);
  EXPECT_FALSE(loop.armed());
  const std::vector<Sent> sent = run(loop, 461, 560, /*feeding=*/true);
  EXPECT_EQ(sent.back().command_deg, kUMin);
  EXPECT_FALSE(loop.tick(at(570)).stepped);
  EXPECT_TRUE(loop.faults().has(Fault::kEStop));
}

TEST(ControlLoop, ScheduledRejectsABadScheduleNamingTheParameter) {
  ScheduledModeParams bad = short_schedule();
  bad.schedule.dwell_max_s = 0.5;  // < dwell_min_s 1
  try {
    ControlLoop loop(controller_params(), safety_params(), std::nullopt, {}, bad);
    ADD_FAILURE() << "no error";
  } catch (const control::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("schedule.dwell"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {  // ensembles (beyond the paper, issue 7)

ddcnet::Ensemble three_member_ensemble() {
  return ddcnet::Ensemble(std::vector<ddcnet::Model>{make_model(31), make_model(32), make_model(33)});
}

/// Drives @p loop (armed, mode ddc, constant target) for @p ticks control ticks with a rising
/// speed and, alongside, a DdcController over @p reference_model fed exactly what the loop's
/// controller is fed (estimator state, target over the horizon, last command); returns the
/// pairs of commands (loop, reference).
std::vector<std::pair<double, double>> drive_alongside(ControlLoop& loop, const ddcnet::Ensemble& reference_model,
                                                       int ticks) {
  ddc::controller::DdcController reference(reference_model, controller_params().ddc);
  control::StateEstimator estimator;
  const std::vector<double> targets(static_cast<std::size_t>(kHorizon), kTargetKmh);
  double last_command = kUMin;
  std::vector<std::pair<double, double>> commands;
  for (int k = 1; k <= ticks; ++k) {
    const double t = at(kSafetyPerTick * k);
    const double speed = 2.0 + 0.4 * k;
    feed(loop, t, speed);
    const TickResult r = loop.tick(t);
    EXPECT_TRUE(r.stepped) << "tick " << k;
    EXPECT_EQ(r.mode, Mode::kDdc);
    control::ControlContext ctx;
    ctx.time_s = t;
    ctx.state = estimator.update(speed, kAnkleDeg, kPeriodS);
    ctx.target_kmh = targets;
    ctx.last_command_deg = last_command;
    last_command = reference.step(ctx);
    commands.emplace_back(r.command_deg, last_command);
  }
  return commands;
}

TEST(ControlLoop, AnEnsembleDrivesDdcModeAsDdcControllerOverTheSameEnsemble) {
  const ddcnet::Ensemble ensemble = three_member_ensemble();
  ControlLoop loop(controller_params(), safety_params(/*arm_on_activate=*/true), ensemble);
  loop.set_initial_mode(Mode::kDdc);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  EXPECT_TRUE(loop.has_model());
  EXPECT_EQ(loop.model_members(), 3);
  const auto commands = drive_alongside(loop, ensemble, 12);
  for (std::size_t k = 0; k < commands.size(); ++k) {
    EXPECT_EQ(commands[k].first, commands[k].second) << "tick " << k + 1;  // the same computation, bit for bit
  }
  EXPECT_FALSE(loop.faults().has(Fault::kNoModel));
}

TEST(ControlLoop, AnEnsembleIsNotItsFirstMember) {
  // The same drive with member 0 alone commands differently: the loop really uses all members.
  const ddcnet::Ensemble ensemble = three_member_ensemble();
  ControlLoop loop(controller_params(), safety_params(/*arm_on_activate=*/true), ensemble);
  loop.set_initial_mode(Mode::kDdc);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  const auto commands = drive_alongside(loop, ddcnet::Ensemble(ensemble.members().front()), 12);
  bool differs = false;
  for (const auto& [ours, single] : commands) differs = differs || ours != single;
  EXPECT_TRUE(differs);
}

TEST(ControlLoop, HotSwapToAnEnsembleNamesTheMemberCount) {
  ControlLoop loop = make_loop(Mode::kPid1, /*arm_on_activate=*/true);
  EXPECT_EQ(loop.model_members(), 0);
  loop.set_model(make_model(3));
  EXPECT_EQ(loop.model_members(), 1);
  std::vector<LoopEvent> events = loop.take_events();
  ASSERT_TRUE(has_event(events, LoopEvent::Kind::kModel, "model: horizon 5"));
  EXPECT_FALSE(has_event(events, LoopEvent::Kind::kModel, "ensemble"));  // a single model reads as before

  loop.set_model(three_member_ensemble());
  EXPECT_EQ(loop.model_members(), 3);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kModel, "ensemble of 3 members"));
  loop.set_mode(Mode::kDdc, at(5));
  feed(loop, at(10), 2.0);
  const TickResult r = loop.tick(at(10));
  ASSERT_TRUE(r.stepped);
  EXPECT_EQ(r.predicted_kmh.size(), static_cast<std::size_t>(kHorizon));
}

// Issue 12: ddc's trust gate is visible per tick (TickResult) and its closing and opening are
// events with the uncertainty and the bound; the loop counts the closed ticks.
TEST(ControlLoop, TrustGateStateIsReportedAndItsClosingAndOpeningAreEvents) {
  ControllerParams params = controller_params();
  params.ddc.trust.enabled = true;
  params.ddc.trust.close_above_kmh = 1.0;
  params.ddc.trust.open_below_kmh = 0.5;
  params.ddc.trust.residual_weight = 1.0;
  params.ddc.trust.residual_lag_ticks = 1;           // the 1-step residual
  params.ddc.trust.residual_time_constant_s = 1e-3;  // unfiltered: the residual is this tick's
  ControlLoop loop(params, safety_params(/*arm_on_activate=*/true), ddcnet::Ensemble(make_model(4)));
  loop.set_initial_mode(Mode::kDdc);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);

  feed(loop, at(10), 2.0);
  TickResult r = loop.tick(at(10));
  ASSERT_TRUE(r.stepped);
  EXPECT_TRUE(r.trust_enabled);
  EXPECT_FALSE(r.trust.closed);
  EXPECT_EQ(r.spread_kmh, 0.0);  // one network: no spread
  loop.take_events();

  // The car is 5 km/h away from the 1-step prediction: the gate closes.
  feed(loop, at(20), r.predicted_kmh.front() + 5.0);
  r = loop.tick(at(20));
  ASSERT_TRUE(r.stepped);
  EXPECT_TRUE(r.trust.closed);
  EXPECT_GT(r.trust.uncertainty_kmh, 4.0);
  EXPECT_GT(r.trust.fallback_weight, 0.0);
  std::vector<LoopEvent> events = loop.take_events();
  EXPECT_TRUE(has_event(events, LoopEvent::Kind::kTrustClosed, "ddc trust gate closed: uncertainty"));
  EXPECT_TRUE(has_event(events, LoopEvent::Kind::kTrustClosed, "> 1.000"));
  EXPECT_EQ(loop.trust_ticks(), 2);
  EXPECT_EQ(loop.trust_closed_ticks(), 1);

  // Still far off: closed, and no second closing event.
  feed(loop, at(30), r.predicted_kmh.front() + 5.0);
  r = loop.tick(at(30));
  EXPECT_TRUE(r.trust.closed);
  EXPECT_FALSE(has_event(loop.take_events(), LoopEvent::Kind::kTrustClosed, "closed"));

  // Exactly where the model said: the residual vanishes and the gate opens again.
  feed(loop, at(40), r.predicted_kmh.front());
  r = loop.tick(at(40));
  EXPECT_FALSE(r.trust.closed);
  EXPECT_LT(r.trust.uncertainty_kmh, 0.5);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kTrustOpened, "ddc trust gate opened: uncertainty"));
  EXPECT_EQ(loop.trust_ticks(), 4);
  EXPECT_EQ(loop.trust_closed_ticks(), 2);
}

TEST(ControlLoop, WithoutATrustGateTheTickSaysSoAndNoGateEventComes) {
  ControlLoop loop(controller_params(), safety_params(/*arm_on_activate=*/true), ddcnet::Ensemble(make_model(4)));
  loop.set_initial_mode(Mode::kDdc);
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  feed(loop, at(10), 2.0);
  TickResult r = loop.tick(at(10));
  feed(loop, at(20), r.predicted_kmh.front() + 5.0);
  r = loop.tick(at(20));
  ASSERT_TRUE(r.stepped);
  EXPECT_FALSE(r.trust_enabled);
  EXPECT_FALSE(r.trust.closed);
  EXPECT_EQ(loop.trust_ticks(), 0);
  EXPECT_EQ(loop.adaptation_text(), "off");
  for (const LoopEvent& e : loop.take_events()) {
    EXPECT_NE(e.kind, LoopEvent::Kind::kTrustClosed);
    EXPECT_NE(e.kind, LoopEvent::Kind::kTrustOpened);
  }
}

}  // namespace

// Issue 12 item 3: mode active explores where the loaded ensemble disagrees, near the targets,
// for active.budget_s, then goes idle as mode scheduled does.
namespace active_mode {

ScheduledModeParams active_params() {
  ScheduledModeParams p = short_schedule();
  p.active.enabled = true;
  p.active.targets_kmh = {5.0};
  p.active.levels_per_target = 3;
  p.active.dwell_s = 2.0;
  p.active_budget_s = 6.0;
  return p;
}

ControlLoop make_active_loop(const std::optional<ddcnet::Ensemble>& model) {
  ControlLoop loop(controller_params(), safety_params(/*arm_on_activate=*/true), model, {}, active_params());
  loop.set_target(TargetProfile::constant(kTargetKmh, 20.0));
  loop.start(0.0);
  return loop;
}

TEST(ControlLoop, ActiveIsRefusedWithoutAnEnsembleAndNamesWhy) {
  ControlLoop none = make_active_loop(std::nullopt);
  ASSERT_TRUE(none.switch_refusal(Mode::kActive));
  EXPECT_NE(none.switch_refusal(Mode::kActive)->find("no model loaded"), std::string::npos);
  EXPECT_THROW(none.set_mode(Mode::kActive, 0.1), control::ControlError);
  ControlLoop single = make_active_loop(ddcnet::Ensemble(make_model(3)));
  ASSERT_TRUE(single.switch_refusal(Mode::kActive));
  EXPECT_NE(single.switch_refusal(Mode::kActive)->find("ensemble of at least 2"), std::string::npos);
  EXPECT_EQ(single.mode(), Mode::kIdle);
}

TEST(ControlLoop, ActiveDwellsAtTheCandidatesNearTheTargetsThenGoesIdleAfterItsBudget) {
  ControlLoop loop = make_active_loop(three_member_ensemble());
  loop.set_mode(Mode::kActive, 0.1);
  ASSERT_NE(loop.active_explorer(), nullptr);
  std::set<double> targets;
  int stepped = 0;
  int k = 1;
  for (; k <= 200 && loop.mode() == Mode::kActive; ++k) {
    const double t = k * kPeriodS;
    feed(loop, t, 4.0 + 0.01 * k);
    const TickResult r = loop.tick(t);
    if (!r.stepped) continue;
    ++stepped;
    EXPECT_EQ(r.mode, Mode::kActive);
    EXPECT_GE(r.target_kmh, 4.0 - 1e-9);  // 5 km/h +- 20 %
    EXPECT_LE(r.target_kmh, 6.0 + 1e-9);
    EXPECT_GE(r.command_deg, kUMin);
    targets.insert(r.target_kmh);
  }
  EXPECT_EQ(stepped, 30) << "6 s at 5 Hz";
  EXPECT_EQ(loop.mode(), Mode::kIdle);
  EXPECT_EQ(loop.active_explorer()->dwells().size(), 3u);
  EXPECT_TRUE(has_event(loop.take_events(), LoopEvent::Kind::kScheduleDone, "active exploration: budget of 6 s done"));
  EXPECT_TRUE(loop.armed()) << "going idle is not a fault";
}

TEST(ControlLoop, ANewSingleNetworkModelInModeActiveIsTheMissingModelFault) {
  ControlLoop loop = make_active_loop(three_member_ensemble());
  loop.set_mode(Mode::kActive, 0.1);
  feed(loop, 0.2, 4.0);
  ASSERT_TRUE(loop.tick(0.2).stepped);
  loop.set_model(make_model(5));  // one network: no spread to explore by
  feed(loop, 0.4, 4.0);
  const TickResult r = loop.tick(0.4);
  EXPECT_FALSE(r.stepped);
  EXPECT_TRUE(loop.faults().has(Fault::kNoModel));
  loop.set_model(three_member_ensemble());  // an ensemble again: a new explorer
  ASSERT_NE(loop.active_explorer(), nullptr);
  EXPECT_TRUE(loop.active_explorer()->dwells().empty());
}

}  // namespace active_mode
