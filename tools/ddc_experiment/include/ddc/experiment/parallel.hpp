#pragma once
/// @file
/// The worker pool of the sweeps (family, tune-pid): independent tasks on up to N threads,
/// results kept in task order, never in finish order, so the outputs are the same for every N.

#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace ddc::experiment {

/// std::thread::hardware_concurrency(), at least 1: the default of --jobs.
int default_jobs();

/// Calls task(i) for every i in [0, count) on min(jobs, count) threads (the calling thread is
/// one of them); each thread takes the next unstarted index, so a long task never holds up
/// the others. Tasks must not share anything they write. Returns when all have finished; if
/// any threw, no further task starts and the exception of the lowest failing index is
/// rethrown (the same one for every @p jobs when the tasks are deterministic).
/// @throws std::invalid_argument if jobs < 1.
void parallel_for(std::size_t count, int jobs, const std::function<void(std::size_t index)>& task);

/// Progress of a sweep in run groups and closed-loop runs, with an ETA. Groups of one kind
/// (e.g. "ddc_best") cost alike, while a DDC run costs ~100 PID runs: so a group not yet run is
/// estimated at the mean wall time of the finished groups of its kind, or, before any has
/// finished, at its planned runs times the mean wall time per run so far. Thread-safe:
/// workers call finished() as their groups end.
class SweepProgress {
 public:
  /// One planned group: its kind and its planned runs (an upper bound where caching may skip).
  struct Planned {
    std::string kind;
    std::size_t runs = 0;
  };

  /// @p what prefixes every line ("family", "tune"); @p jobs = the workers sharing the groups.
  SweepProgress(std::string what, std::vector<Planned> groups, int jobs,
                std::function<void(const std::string& line)> sink);

  /// Counts planned group @p index as finished after @p wall_s seconds with @p runs runs and
  /// emits one line: "<what>: <label>; groups g/G, runs r/R, <elapsed> elapsed, ETA <t>".
  void finished(std::size_t index, const std::string& label, std::size_t runs, double wall_s);

 private:
  std::mutex mutex_;
  std::string what_;
  std::vector<Planned> planned_;
  std::vector<bool> done_;
  int jobs_;
  std::size_t groups_ = 0, runs_ = 0, total_runs_ = 0;
  double wall_s_ = 0;  ///< summed wall time of the finished groups
  std::map<std::string, std::pair<std::size_t, double>> by_kind_;  ///< kind → (finished, wall s)
  std::function<void(const std::string&)> sink_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// "12 s", "3 min 05 s", "1 h 02 min".
std::string format_duration(double seconds);

}  // namespace ddc::experiment
