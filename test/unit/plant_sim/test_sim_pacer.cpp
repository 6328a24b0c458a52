// SimPacer: steps owed for elapsed wall time × factor / dt, without drift, falling behind
// without skipping; the output schedule on the step grid; the achieved-factor meter.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>

#include "ddc/plant_sim/sim_pacer.hpp"

namespace ddc::plant_sim {
namespace {

using namespace std::chrono_literals;

constexpr double kDt = 0.001;
constexpr Nanos kWall0 = 12345s;  // an arbitrary steady-clock origin

TEST(SimPacer, OwesElapsedWallTimeTimesFactorOverDt) {
  SimPacer real_time(kDt, 1.0);
  real_time.start(kWall0, 0);
  EXPECT_EQ(real_time.steps_owed(kWall0, 0), 0u);
  EXPECT_EQ(real_time.steps_owed(kWall0 + 500ms, 0), 500u);
  EXPECT_EQ(real_time.steps_owed(kWall0 + 500ms, 200), 300u);
  EXPECT_EQ(real_time.steps_owed(kWall0 + 999us, 0), 0u) << "a step is owed only once its whole dt has passed";

  SimPacer fast(kDt, 10.0);
  fast.start(kWall0, 0);
  EXPECT_EQ(fast.steps_owed(kWall0 + 500ms, 0), 5000u);
  SimPacer slow(kDt, 0.5);
  slow.start(kWall0, 0);
  EXPECT_EQ(slow.steps_owed(kWall0 + 500ms, 0), 250u);
}

TEST(SimPacer, NeverOwesStepsWhenAheadOrBeforeTheAnchor) {
  SimPacer p(kDt, 2.0);
  p.start(kWall0, 1000);
  EXPECT_EQ(p.steps_owed(kWall0 - 1s, 1000), 0u);
  EXPECT_EQ(p.steps_owed(kWall0 + 1ms, 5000), 0u);
  EXPECT_EQ(p.backlog_s(kWall0 + 1ms, 5000), 0.0);
}

TEST(SimPacer, DoesNotDriftOverAnHourOfIrregularWakeUps) {
  SimPacer p(kDt, 20.0);
  p.start(kWall0, 0);
  std::uint64_t done = 0;
  Nanos wall = kWall0;
  // Wake-ups at irregular intervals (a loaded machine): 0.3 ms, 1.7 ms, 0.9 ms, ... repeated.
  const Nanos gaps[] = {300us, 1700us, 900us, 2300us, 50us};
  for (int i = 0; wall < kWall0 + 3600s; ++i) {
    wall += gaps[i % 5];
    done += p.steps_owed(wall, done);
  }
  EXPECT_EQ(done, p.target_steps(wall));
  EXPECT_EQ(done, static_cast<std::uint64_t>((wall - kWall0).count() * 20 / 1'000'000))
      << "sim time = floor(wall time × factor / dt), exactly";
}

TEST(SimPacer, FallsBehindWithoutSkippingAndCatchesUp) {
  SimPacer p(kDt, 10.0);  // owes 10 steps per wall ms
  p.start(kWall0, 0);
  std::uint64_t done = 0;
  Nanos wall = kWall0;
  // A machine that manages 4 steps per wall ms for one second falls 6 steps behind per ms.
  for (int ms = 0; ms < 1000; ++ms) {
    wall += 1ms;
    done += std::min<std::uint64_t>(p.steps_owed(wall, done), 4);
  }
  EXPECT_EQ(done, 4000u);
  EXPECT_EQ(p.steps_owed(wall, done), 6000u) << "every step not run is still owed";
  EXPECT_DOUBLE_EQ(p.backlog_s(wall, done), 6000 * kDt / 10.0) << "0.6 s of wall time behind";

  // Then it can do 100 steps per ms: it runs every owed step and is back on schedule.
  for (int ms = 0; ms < 200; ++ms) {
    wall += 1ms;
    done += std::min<std::uint64_t>(p.steps_owed(wall, done), 100);
  }
  EXPECT_EQ(p.steps_owed(wall, done), 0u);
  EXPECT_EQ(done, 12000u) << "1.2 s of wall × 10 / 1 ms, none skipped";
}

TEST(SimPacer, LimitBacklogGivesUpTheDelayBeyondTheBound) {
  SimPacer p(kDt, 10.0);  // owes 10 steps per wall ms
  p.start(kWall0, 0);
  // A 1 s stall: 10 000 steps owed, 1 s of wall time behind.
  const Nanos wall = kWall0 + 1s;
  EXPECT_DOUBLE_EQ(p.limit_backlog(wall, 0, 2.0), 0.0) << "within the bound: nothing given up";
  EXPECT_EQ(p.steps_owed(wall, 0), 10000u);
  EXPECT_NEAR(p.limit_backlog(wall, 0, 0.05), 0.95, 1e-12);
  EXPECT_EQ(p.steps_owed(wall, 0), 500u) << "0.05 s of wall time x 10 / 1 ms still owed, no more";
  EXPECT_NEAR(p.backlog_s(wall, 0), 0.05, 1e-12);
  // From there the schedule goes on at the factor, without drift.
  EXPECT_EQ(p.steps_owed(wall + 100ms, 500), 1000u);
}

TEST(SimPacer, RestartDoesNotOweTheTimeSpentStopped) {
  SimPacer p(kDt, 1.0);
  p.start(kWall0, 0);
  EXPECT_EQ(p.steps_owed(kWall0 + 1s, 0), 1000u);
  // Deactivated after 1000 steps, activated again 4 s later.
  p.start(kWall0 + 5s, 1000);
  EXPECT_EQ(p.steps_owed(kWall0 + 5s, 1000), 0u);
  EXPECT_EQ(p.steps_owed(kWall0 + 5s + 100ms, 1000), 100u);
}

TEST(SimPacer, DueTimeIsTheFirstWallTimeAStepIsOwed) {
  for (double factor : {1.0, 3.0, 20.0, 0.3, 1000.0}) {
    SCOPED_TRACE("factor " + std::to_string(factor));
    SimPacer p(kDt, factor);
    p.start(kWall0, 7);
    for (std::uint64_t step = 8; step < 200; step += 13) {
      const Nanos due = p.due_time(step);
      EXPECT_GE(p.target_steps(due), step);
      EXPECT_LT(p.target_steps(due - 1ns), step);
    }
  }
}

TEST(SimPacer, RejectsANonPositiveOrNonFiniteStepOrFactor) {
  EXPECT_THROW(SimPacer(0.0, 1.0), SimConfigError);
  EXPECT_THROW(SimPacer(kDt, 0.0), SimConfigError);
  EXPECT_THROW(SimPacer(kDt, -2.0), SimConfigError);
  try {
    SimPacer(kDt, std::numeric_limits<double>::quiet_NaN());
    ADD_FAILURE() << "a NaN factor was accepted";
  } catch (const SimConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("real_time_factor"), std::string::npos) << e.what();
  }
}

TEST(StepsPerPeriod, GivesWholeStepsPerOutputPeriod) {
  EXPECT_EQ(steps_per_period(1000, kDt, "clock_rate_hz"), 1u);
  EXPECT_EQ(steps_per_period(200, kDt, "muscle_state_rate_hz"), 5u);
  EXPECT_EQ(steps_per_period(50, kDt, "x"), 20u);
  EXPECT_EQ(steps_per_period(10, kDt, "x"), 100u);
  EXPECT_EQ(steps_per_period(500, 0.002, "x"), 1u);
  EXPECT_EQ(steps_per_period(100, 0.0005, "x"), 20u);
}

TEST(StepsPerPeriod, RejectsAPeriodThatIsNotWholeStepsNamingTheParameter) {
  try {
    steps_per_period(300, kDt, "clock_rate_hz");
    ADD_FAILURE() << "300 Hz on a 1 ms step was accepted";
  } catch (const SimConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("clock_rate_hz = 300"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sim.dt = 0.001"), std::string::npos) << e.what();
  }
  EXPECT_THROW(steps_per_period(1000, 0.004, "clock_rate_hz"), SimConfigError) << "a period shorter than a step";
  EXPECT_THROW(steps_per_period(0, kDt, "clock_rate_hz"), SimConfigError);
}

TEST(RealTimeMeter, MeasuresSimSecondsPerWallSecondPerWindow) {
  RealTimeMeter m;
  m.reset(kWall0, 0.0);
  EXPECT_DOUBLE_EQ(m.measure(kWall0 + 1s, 20.0), 20.0);
  EXPECT_DOUBLE_EQ(m.measure(kWall0 + 3s, 23.0), 1.5) << "the second window only";
  EXPECT_DOUBLE_EQ(m.measure(kWall0 + 3s, 23.0), 0.0) << "no wall time passed";
}

}  // namespace
}  // namespace ddc::plant_sim
