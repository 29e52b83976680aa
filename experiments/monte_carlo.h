// The Monte Carlo runner: trials 0..M-1 on a pool of worker threads, and
// over the processes of an MPI job, each trial computed from its own index
// only (its generators are seeded from (seed, trial), see datasets/sim2d.h),
// and results reduced in trial order by one process, so that a study's
// numbers depend neither on the number of threads nor on that of processes.
#ifndef DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_
#define DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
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

// The number of worker threads for a --threads value: 0 means all cores,
// shared by the `processes_on_host` processes of an MPI job that run on this
// host (at least one thread each).
int ResolveThreads(int requested, int processes_on_host = 1);

// The processes of a run over several (the ranks of an MPI job,
// experiments/mpi_trials.h) as the runner needs them: their number, this
// one's rank, and byte messages from the others to rank 0. Called only from
// the thread that called RunTrials.
class TrialRanks {
 public:
  virtual ~TrialRanks() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // On a rank other than 0: sends `bytes` to rank 0.
  virtual void Send(const std::vector<std::uint8_t>& bytes) = 0;
  // On rank 0: the next message another rank sent, if one arrives within
  // `wait`.
  virtual std::optional<std::vector<std::uint8_t>> Receive(std::chrono::milliseconds wait) = 0;
};

// How a trial's result crosses processes (a study's: experiments/trial_result.h):
// the trial index and the result as bytes, and back.
template <class Result>
struct TrialCodec {
  std::function<std::vector<std::uint8_t>(int, const Result&)> encode;
  std::function<std::pair<int, Result>(const std::vector<std::uint8_t>&)> decode;
};

// The rank that runs trial m in a run over `size` processes: round robin, so
// that rank 0 receives the trials about in the order it reduces them.
inline int RankOfTrial(int trial, int size) { return trial % size; }

// Runs run(m) for m = 0..trials-1 on `threads` threads and calls
// reduce(m, result) in increasing m (one call at a time). If a trial
// throws, the remaining trials are abandoned and the first exception is
// rethrown here.
//
// With `ranks` of more than one process, this process runs its own trials
// (RankOfTrial) on `threads` threads: rank 0 reduces every trial, the
// others' as they arrive (decoded by `codec`), and its `progress` counts
// them all; the other ranks send theirs, encoded, to rank 0 and never call
// reduce. A failure (of a trial, or of a message) is rethrown on its rank
// only; the caller must then end the job (mpi_trials.h, Abort), where the
// other ranks would wait for it.
template <class Result>
void RunTrials(int trials, int threads, const std::function<Result(int)>& run,
               const std::function<void(int, Result&&)>& reduce, ProgressLine* progress,
               TrialRanks* ranks = nullptr, const TrialCodec<Result>& codec = {}) {
  const int size = ranks != nullptr ? ranks->size() : 1;
  const int rank = ranks != nullptr ? ranks->rank() : 0;
  // This process's trials: rank, rank + size, ... (all of them in one).
  const int local = trials > rank ? (trials - rank + size - 1) / size : 0;
  std::atomic<int> next_local{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;                 // guards everything below
  std::condition_variable changed;  // a result in the outbox, or a failure
  std::map<int, Result> finished;   // results waiting for their predecessors
  int next_to_reduce = 0;
  std::deque<std::vector<std::uint8_t>> outbox;  // encoded, for rank 0
  std::exception_ptr error;

  // With the mutex held.
  const auto add = [&](int m, Result&& result) {
    finished.emplace(m, std::move(result));
    for (auto it = finished.begin(); it != finished.end() && it->first == next_to_reduce;
         it = finished.erase(it)) {
      reduce(it->first, std::move(it->second));
      ++next_to_reduce;
    }
    if (progress != nullptr) progress->TrialDone(m);
  };
  // In a catch block.
  const auto fail = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    if (!error) error = std::current_exception();
    failed = true;
    changed.notify_all();
  };
  const auto worker = [&] {
    while (!failed) {
      const int i = next_local++;
      if (i >= local) return;
      const int m = rank + i * size;
      try {
        Result result = run(m);
        if (rank == 0) {
          std::lock_guard<std::mutex> lock(mutex);
          add(m, std::move(result));
        } else {
          std::vector<std::uint8_t> bytes = codec.encode(m, result);
          std::lock_guard<std::mutex> lock(mutex);
          outbox.push_back(std::move(bytes));
          changed.notify_all();
        }
      } catch (...) {
        fail();
      }
    }
  };

  std::vector<std::thread> pool;
  if (size == 1) {
    const int count = std::max(1, std::min(threads, trials));
    for (int t = 1; t < count; ++t) pool.emplace_back(worker);
    worker();
  } else {
    // The workers run the trials; this thread talks to the other ranks.
    const int count = local > 0 ? std::max(1, std::min(threads, local)) : 0;
    for (int t = 0; t < count; ++t) pool.emplace_back(worker);
    try {
      if (rank == 0) {
        for (int remote = trials - local; remote > 0 && !failed;) {
          std::optional<std::vector<std::uint8_t>> bytes =
              ranks->Receive(std::chrono::milliseconds(100));
          if (!bytes) continue;
          std::pair<int, Result> trial = codec.decode(*bytes);
          const int m = trial.first;
          const std::lock_guard<std::mutex> lock(mutex);
          if (m < 0 || m >= trials || RankOfTrial(m, size) == 0 || m < next_to_reduce ||
              finished.count(m) > 0) {
            throw std::logic_error("RunTrials: rank 0 received trial " + std::to_string(m) +
                                   ", which it does not expect from another of the job's " +
                                   std::to_string(size) + " ranks");
          }
          add(m, std::move(trial.second));
          --remote;
        }
      } else {
        for (int sent = 0; sent < local; ++sent) {
          std::unique_lock<std::mutex> lock(mutex);
          changed.wait(lock, [&] { return failed || !outbox.empty(); });
          if (failed) break;
          const std::vector<std::uint8_t> bytes = std::move(outbox.front());
          outbox.pop_front();
          lock.unlock();
          ranks->Send(bytes);
        }
      }
    } catch (...) {
      fail();
    }
  }
  for (std::thread& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);
  if (progress != nullptr) progress->Finish();
}

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_MONTE_CARLO_H_
