#include "experiments/monte_carlo.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace dclipse::experiments {

ProgressLine::ProgressLine(int total, std::ostream* out, std::chrono::milliseconds interval)
    : total_(total),
      out_(out),
      interval_(interval),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_ - interval) {
  if (out_ != nullptr) ticker_ = std::thread([this] { Tick(); });
}

ProgressLine::~ProgressLine() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }
  wake_.notify_all();
  if (ticker_.joinable()) ticker_.join();
}

void ProgressLine::Running(int trial, const std::string& what) {
  const std::lock_guard<std::mutex> lock(mutex_);
  running_[trial] = {what, std::chrono::steady_clock::now()};
}

void ProgressLine::TrialDone(int trial) {
  const std::lock_guard<std::mutex> lock(mutex_);
  running_.erase(trial);
  ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (done_ == total_ || now - last_print_ >= interval_) Print(now);
}

void ProgressLine::Finish() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
    if (out_ != nullptr) *out_ << "\n" << std::flush;
  }
  wake_.notify_all();
  if (ticker_.joinable()) ticker_.join();
}

void ProgressLine::Print(std::chrono::steady_clock::time_point now) {
  if (out_ == nullptr || stopped_) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0.0 ? done_ / elapsed : 0.0;
  char head[96];
  std::snprintf(head, sizeof(head), "trials %d/%d | %.2f trials/s", done_, total_, rate);
  std::string line = head;
  if (rate > 0.0) {
    std::snprintf(head, sizeof(head), " | %.0f s left", std::ceil((total_ - done_) / rate));
    line += head;
  }
  for (const auto& [trial, run] : running_) {
    std::snprintf(head, sizeof(head), " | trial %d: %s %.0f s", trial, run.what.c_str(),
                  std::floor(std::chrono::duration<double>(now - run.since).count()));
    line += head;
  }
  // Blanks over what a longer line before it left.
  const size_t length = line.size();
  if (length < last_length_) line.append(last_length_ - length, ' ');
  last_length_ = length;
  *out_ << '\r' << line << std::flush;
}

void ProgressLine::Tick() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopped_) {
    wake_.wait_for(lock, interval_);
    if (stopped_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!running_.empty() && now - last_print_ >= interval_) Print(now);
  }
}

int ResolveThreads(int requested, int processes_on_host) {
  if (requested > 0) return requested;
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / std::max(1, processes_on_host));
}

}  // namespace dclipse::experiments
