#include "experiments/estimator.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace dclipse::experiments {
namespace {

// Event times are k / rate for integer k; anything closer than this is the
// same instant.
constexpr double kSameTime = 1e-9;

}  // namespace

std::vector<double> EvaluationTimes(const datasets::Sim2dConfig& config, double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    throw std::invalid_argument("evaluation rate " + std::to_string(rate_hz) +
                                " Hz: must be finite and > 0");
  }
  const double ratio = config.odometry_rate_hz / rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1.0) {
    throw std::invalid_argument("evaluation rate " + std::to_string(rate_hz) +
                                " Hz: must divide the odometry rate " +
                                std::to_string(config.odometry_rate_hz) + " Hz");
  }
  const int count = static_cast<int>(std::floor(config.duration_s * rate_hz + 1e-9));
  std::vector<double> times;
  times.reserve(count + 1);
  for (int k = 0; k <= count; ++k) times.push_back(k / rate_hz);
  return times;
}

void Replay(const datasets::Sim2dTrial& trial, const std::vector<double>& eval_times,
            const std::function<void(const datasets::Event&)>& on_event,
            const std::function<void(int)>& on_evaluate) {
  size_t next = 0;
  for (const datasets::Event& event : trial.events) {
    while (next < eval_times.size() && eval_times[next] < event.time - kSameTime) {
      on_evaluate(static_cast<int>(next++));
    }
    on_event(event);
  }
  while (next < eval_times.size()) on_evaluate(static_cast<int>(next++));
}

}  // namespace dclipse::experiments
