#include "ddc/experiment/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ddc::experiment {

int default_jobs() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void parallel_for(std::size_t count, int jobs, const std::function<void(std::size_t)>& task) {
  if (jobs < 1) throw std::invalid_argument("jobs = " + std::to_string(jobs) + ": must be >= 1");
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  std::size_t error_index = count;
  std::exception_ptr error;
  const auto worker = [&] {
    for (std::size_t i; !failed.load() && (i = next.fetch_add(1)) < count;) {
      try {
        task(i);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        failed = true;
      }
    }
  };
  const std::size_t threads = std::min(static_cast<std::size_t>(jobs), count);
  std::vector<std::jthread> helpers;
  for (std::size_t t = 1; t < threads; ++t) helpers.emplace_back(worker);
  worker();
  helpers.clear();  // joins
  if (error) std::rethrow_exception(error);
}

std::string format_duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buffer[48];
  if (s < 60) {
    std::snprintf(buffer, sizeof buffer, "%ld s", s);
  } else if (s < 3600) {
    std::snprintf(buffer, sizeof buffer, "%ld min %02ld s", s / 60, s % 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%ld h %02ld min", s / 3600, (s % 3600) / 60);
  }
  return buffer;
}

SweepProgress::SweepProgress(std::string what, std::vector<Planned> groups, int jobs,
                             std::function<void(const std::string&)> sink)
    : what_(std::move(what)),
      planned_(std::move(groups)),
      done_(planned_.size(), false),
      jobs_(std::max(1, jobs)),
      sink_(std::move(sink)) {
  for (const Planned& g : planned_) total_runs_ += g.runs;
}

void SweepProgress::finished(std::size_t index, const std::string& label, std::size_t runs, double wall_s) {
  const std::lock_guard lock(mutex_);
  if (index >= planned_.size() || done_[index]) return;
  done_[index] = true;
  ++groups_;
  runs_ += runs;
  wall_s_ += wall_s;
  auto& kind = by_kind_[planned_[index].kind];
  ++kind.first;
  kind.second += wall_s;
  if (!sink_) return;
  // Work left in group wall seconds, shared by the workers (groups still running count whole).
  const double per_run_s = runs_ ? wall_s_ / static_cast<double>(runs_) : 0.0;
  double left_s = 0;
  std::size_t left_groups = 0;
  for (std::size_t i = 0; i < planned_.size(); ++i) {
    if (done_[i]) continue;
    ++left_groups;
    const auto it = by_kind_.find(planned_[i].kind);
    left_s += it != by_kind_.end() ? it->second.second / static_cast<double>(it->second.first)
                                   : per_run_s * static_cast<double>(planned_[i].runs);
  }
  const double workers = static_cast<double>(std::min<std::size_t>(static_cast<std::size_t>(jobs_),
                                                                    std::max<std::size_t>(left_groups, 1)));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  sink_(what_ + ": " + label + "; groups " + std::to_string(groups_) + "/" + std::to_string(planned_.size()) +
        ", runs " + std::to_string(runs_) + "/" + std::to_string(std::max(total_runs_, runs_)) + ", " +
        format_duration(elapsed_s) + " elapsed, ETA " + format_duration(left_s / workers));
}

}  // namespace ddc::experiment
