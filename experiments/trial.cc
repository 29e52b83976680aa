#include "experiments/trial.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "consensus/agent.h"

namespace dclipse::experiments {

std::vector<double> EvaluationTimes(double duration_s, double grid_rate_hz, double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    throw std::invalid_argument("evaluation rate " + std::to_string(rate_hz) +
                                " Hz: must be finite and > 0");
  }
  const double ratio = grid_rate_hz / rate_hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1.0) {
    throw std::invalid_argument("evaluation rate " + std::to_string(rate_hz) +
                                " Hz: must divide the data's rate " + std::to_string(grid_rate_hz) +
                                " Hz");
  }
  const int count = static_cast<int>(std::floor(duration_s * rate_hz + 1e-9));
  std::vector<double> times;
  times.reserve(count + 1);
  for (int k = 0; k <= count; ++k) times.push_back(k / rate_hz);
  return times;
}

std::vector<TeamEvent> AllEvents(const Trial& trial) {
  std::vector<TeamEvent> events;
  trial.ForEachEvent([&](const TeamEvent& event) { events.push_back(event); });
  return events;
}

void Replay(const Trial& trial, const std::vector<double>& eval_times,
            const std::function<void(const TeamEvent&)>& on_event,
            const std::function<void(int)>& on_evaluate) {
  size_t next = 0;
  trial.ForEachEvent([&](const TeamEvent& event) {
    while (next < eval_times.size() && eval_times[next] < event.time - consensus::kSameInstant) {
      on_evaluate(static_cast<int>(next++));
    }
    on_event(event);
  });
  while (next < eval_times.size()) on_evaluate(static_cast<int>(next++));
}

}  // namespace dclipse::experiments
