#include "experiments/monte_carlo.h"

#include <cmath>
#include <cstdio>

namespace dclipse::experiments {

ProgressLine::ProgressLine(int total, std::ostream* out)
    : total_(total),
      out_(out),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_ - std::chrono::seconds(1)) {}

void ProgressLine::Update(int done) {
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_print_ < std::chrono::milliseconds(500)) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0.0 ? done / elapsed : 0.0;
  const double left = rate > 0.0 ? (total_ - done) / rate : 0.0;
  char line[128];
  std::snprintf(line, sizeof(line), "\rtrials %d/%d | %.2f trials/s | %.0f s left   ", done, total_,
                rate, std::ceil(left));
  *out_ << line << std::flush;
}

void ProgressLine::Finish() { *out_ << "\n" << std::flush; }

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned cores = std::thread::hardware_concurrency();
  return cores == 0 ? 1 : static_cast<int>(cores);
}

}  // namespace dclipse::experiments
