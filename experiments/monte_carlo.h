// The Monte Carlo runner: trials 0..M-1 on a pool of worker threads, each
// trial computed from its own index only (its generators are seeded from
// (seed, trial), see datasets/sim2d.h), and results reduced in trial order,
// so that a study's numbers do not depend on the number of threads.
#ifndef DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_
#define DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

namespace dclipse::experiments {

// "trials 12/200 | 3.40 trials/s | 52 s left | trial 12: batch 6 s", rewritten
// in place at most once per interval, and a final line. It names what each
// running trial is doing and for how long (Running), and a ticker thread
// redraws it every interval while trials run, so that a long trial shows
// that it is working. Thread-safe.
class ProgressLine {
 public:
  ProgressLine(int total, std::ostream* out,
               std::chrono::milliseconds interval = std::chrono::milliseconds(500));
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // Trial m is now running `what` (e.g. an estimator's name).
  void Running(int trial, const std::string& what);
  // Trial m has ended.
  void TrialDone(int trial);
  // Stops the ticker and ends the line.
  void Finish();

 private:
  struct Run {
    std::string what;
    std::chrono::steady_clock::time_point since;
  };
  void Print(std::chrono::steady_clock::time_point now);  // with mutex_ held
  void Tick();

  const int total_;
  std::ostream* const out_;
  const std::chrono::milliseconds interval_;
  const std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;  // guards everything below
  std::condition_variable wake_;
  bool stopped_ = false;
  int done_ = 0;
  std::map<int, Run> running_;
  std::chrono::steady_clock::time_point last_print_;
  size_t last_length_ = 0;
  std::thread ticker_;
};

// The number of worker threads for a --threads value: 0 means all cores.
int ResolveThreads(int requested);

// Runs run(m) for m = 0..trials-1 on `threads` threads and calls
// reduce(m, result) in increasing m (one call at a time). If a trial
// throws, the remaining trials are abandoned and the first exception is
// rethrown here.
template <class Result>
void RunTrials(int trials, int threads, const std::function<Result(int)>& run,
               const std::function<void(int, Result&&)>& reduce, ProgressLine* progress) {
  std::atomic<int> next_trial{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;                // guards everything below
  std::map<int, Result> finished;  // results waiting for their predecessors
  int next_to_reduce = 0;
  std::exception_ptr error;

  const auto worker = [&] {
    while (!failed) {
      const int m = next_trial++;
      if (m >= trials) return;
      try {
        Result result = run(m);
        std::lock_guard<std::mutex> lock(mutex);
        finished.emplace(m, std::move(result));
        for (auto it = finished.begin(); it != finished.end() && it->first == next_to_reduce;
             it = finished.erase(it)) {
          reduce(it->first, std::move(it->second));
          ++next_to_reduce;
        }
        if (progress != nullptr) progress->TrialDone(m);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  const int count = std::max(1, std::min(threads, trials));
  std::vector<std::thread> pool;
  for (int t = 1; t < count; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
  if (progress != nullptr) progress->Finish();
}

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_
