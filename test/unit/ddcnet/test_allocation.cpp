// DdcOptimizer::solve allocates nothing after its first call. This binary replaces malloc and
// friends (glibc lets an executable interpose them) to count every heap allocation, which
// catches operator new and Eigen's aligned allocations alike.

#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "ddc/ddcnet/ensemble.hpp"
#include "ddc/ddcnet/offset_estimator.hpp"
#include "ddc/ddcnet/optimizer.hpp"
#include "ddc/ddcnet/state_history.hpp"
#include "ddc/ddcnet/train.hpp"
#include "test_helpers.hpp"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* ptr);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t count_, std::size_t size) {
  count();
  return __libc_calloc(count_, size);
}
void* realloc(void* ptr, std::size_t size) {
  count();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count();
  *out = __libc_memalign(alignment, size);
  return *out == nullptr ? 12 /* ENOMEM */ : 0;
}
}

namespace ddc::ddcnet {
namespace {

long allocations_during(const std::function<void()>& work) {
  g_allocations = 0;
  g_counting = true;
  work();
  g_counting = false;
  return g_allocations;
}

TEST(Allocation, CounterSeesOperatorNewAndEigen) {
  static int* volatile sink = nullptr;  // volatile: the compiler may not elide the new
  EXPECT_GE(allocations_during([] {
              sink = new int(3);
              delete sink;
            }),
            1);
  EXPECT_GE(allocations_during([] {
              Eigen::MatrixXf m(80, 11);
              m.setZero();
            }),
            1);
}

TEST(Allocation, SolveAllocatesNothingAfterTheFirstCall) {
  // A trained model of the paper's shape, the paper's parameters.
  TrainOptions options;
  options.epochs = 2;
  const Model model = train(test::synthetic_stream(300, 1), NetworkShape{}, options).model;
  DdcOptimizer optimizer(model, OptimizerParams{});
  const std::array<double, 4> state = {5.0, 0.2, 15.0, 1.0};
  std::array<double, 30> ramp{};
  for (std::size_t k = 0; k < ramp.size(); ++k) ramp[k] = 5.0 + 0.1 * static_cast<double>(k);
  const double constant = 8.0;
  optimizer.solve(state, std::span(&constant, 1));  // first step: constant fill
  const long steady = allocations_during([&] {
    for (int i = 0; i < 20; ++i) {
      optimizer.solve(state, std::span(&constant, 1));
      optimizer.solve(state, ramp);
    }
    optimizer.reset();
    optimizer.solve(state, std::span(&constant, 1));  // first-step path as well
  });
  EXPECT_EQ(steady, 0);
}

/// Allocations of 29 warm control steps (history state, offset estimate, solve, record) of an
/// ensemble of @p members delta models with state layout @p layout, after a first step.
long warm_step_allocations(StateLayout layout, int members, const OffsetParams& offset_params,
                           bool per_step_offsets) {
  TrainOptions options;
  options.epochs = 2;
  NetworkShape shape;
  shape.state_layout = layout;
  shape.state_dim = shape.state_layout.state_dim();
  shape.output_mode = OutputMode::kDelta;
  const std::vector<StreamRow> stream = test::synthetic_stream(300, 1);
  std::vector<Model> trained;
  for (int m = 1; m <= members; ++m) {
    options.seed = static_cast<std::uint64_t>(m);
    trained.push_back(train(stream, shape, options).model);
  }
  DdcOptimizer optimizer(Ensemble(std::move(trained)), OptimizerParams{});
  StateHistory history(shape.state_layout);
  OffsetEstimator estimator(offset_params);
  const double target = 8.0;
  const auto step = [&](std::size_t t) {
    const std::span<const double> state = history.state(stream[t]);
    const double offset = estimator.update(stream[t].velocity_kmh, target, 0.2);
    const auto solution =
        per_step_offsets ? optimizer.solve(state, std::span(&target, 1), estimator.offsets_kmh())
                         : optimizer.solve(state, std::span(&target, 1), std::span(&offset, 1));
    estimator.record_prediction(solution.predicted_kmh);
    history.push(stream[t]);
  };
  step(0);
  return allocations_during([&] {
    for (std::size_t t = 1; t < 30; ++t) step(t);
  });
}

// The options beyond the paper keep the control step allocation-free: history state,
// offset estimate, a 3-member ensemble and the offset overload.
TEST(Allocation, StepWithEveryOptionAllocatesNothingAfterTheFirstCall) {
  EXPECT_EQ(warm_step_allocations({3, 2}, 3, OffsetParams{}, false), 0);
}

// The per-step offset (config/ddc_best.yaml's) allocates at its first recorded prediction only.
TEST(Allocation, StepWithThePerStepOffsetAllocatesNothingAfterTheFirstCall) {
  OffsetParams offset_params;
  offset_params.per_step = true;
  offset_params.ki_per_s = 0.3;
  EXPECT_EQ(warm_step_allocations({5, 5}, 3, offset_params, true), 0);
}

}  // namespace
}  // namespace ddc::ddcnet
