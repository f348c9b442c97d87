// injective_param/stage.hpp — what every pipeline stage reports, and how it is told to stop.
//
//   StageStats    time, iterations, flips before/after, energy before/after and a per-iteration
//                 history (energy or flip count) of one stage; solve() collects one per stage.
//   StageControl  a deadline (Options::time_limit_s) and a progress callback: long loops call
//                 expired() once per iteration and stop early, returning their best state;
//                 loops with long iterations ask expires_within(last iteration's seconds), and
//                 leave that duration in step_seconds for the next loop's first iteration.
//                 `stop_requested` (Options::stop_requested), when it reads true, stops them as
//                 the deadline does; `cancelled` too, for a result that is not wanted (solve()
//                 drops an attempt run alongside one that certified first).
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace injective_param {

struct StageStats {
  std::string stage;  // "init", "similarity_fit", "scaffold", "move", "flip_removal", "remesh", "pull", "sd_optimizer"
  double seconds = 0;
  int iterations = 0;
  int flips_before = -1;  // -1: not measured by this stage
  int flips_after = -1;
  double energy_before = std::numeric_limits<double>::quiet_NaN();
  double energy_after = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> history;  // per iteration: energy (optimizers) or flip count (flip removal)
  bool stopped_by_time = false;  // by the deadline or a stop request (StageControl::expired())
};

struct StageControl {
  using Clock = std::chrono::steady_clock;
  Clock::time_point deadline = Clock::time_point::max();
  std::function<void(const std::string& stage, double fraction)> progress;
  // The duration of the last SCAF iteration, whichever run it was in: the prediction for the
  // first iteration of the next run (which has no duration of its own to go by) and for flip
  // removal's factorization, of the same size. Mutable: a measurement the stages pass on, not a
  // setting (stages see the control as const).
  mutable double step_seconds = 0;
  const std::atomic<bool>* stop_requested = nullptr;  // optional: true = stop now as at the deadline
  const std::atomic<bool>* cancelled = nullptr;  // optional: true = stop now, the result is not wanted

  bool expired() const { return is_cancelled() || is_stop_requested() || Clock::now() >= deadline; }
  // True when work expected to take `seconds` would end past the deadline (expires_within(0) is
  // expired()): a loop whose steps are long (a SCAF iteration at 288k vertices takes 4–6 s)
  // asks this with its last step's duration, so that it stops before the deadline, not after.
  bool expires_within(double seconds) const {
    return is_cancelled() || is_stop_requested() ||
           std::chrono::duration<double>(deadline - Clock::now()).count() <= seconds;
  }
  bool is_cancelled() const { return cancelled && cancelled->load(std::memory_order_relaxed); }
  bool is_stop_requested() const { return stop_requested && stop_requested->load(std::memory_order_relaxed); }
  void report(const std::string& stage, double fraction) const {
    if (progress) progress(stage, fraction);
  }
};

// Seconds since `start`, for StageStats::seconds.
inline double seconds_since(StageControl::Clock::time_point start) {
  return std::chrono::duration<double>(StageControl::Clock::now() - start).count();
}

}  // namespace injective_param
