// What every estimator run on a simulated trial produces, and the interface
// the Monte Carlo study drives: at each evaluation time, each observer's
// belief (mean and tangent covariance) of each robot it estimates. Observer
// 0 is a centralized estimator; observers 1..N are the robots of a
// distributed one.
#ifndef DCLIPSE_EXPERIMENTS_ESTIMATOR_H_
#define DCLIPSE_EXPERIMENTS_ESTIMATOR_H_

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "datasets/sim2d.h"
#include "lie/se2.h"

namespace dclipse::experiments {

// One observer's belief of one target over the evaluation times.
struct TrackedBelief {
  int observer = 0;
  int target = 0;
  std::vector<lie::SE2::Element> mean;      // one per evaluation time
  std::vector<Eigen::Matrix3d> covariance;  // tangent [heading, x, y]
};

struct CommunicationTotals {
  long messages = 0;         // broadcasts: RMIs and consensus messages
  long bytes = 0;            // their serialized sizes
  long consensus_bytes = 0;  // of which consensus (shared-state) messages
  long exchanges = 0;        // scheduled consensus exchanges
};

struct EstimatorOutput {
  std::vector<TrackedBelief> beliefs;  // sorted by (observer, target)
  CommunicationTotals communication;
  // Rejected, gated or dropped inputs, keyed "type/reason".
  std::map<std::string, long> rejected;
};

class Estimator2d {
 public:
  virtual ~Estimator2d() = default;
  virtual std::string name() const = 0;
  // "centralized", "batch" or "distributed" (summary.json's "kind").
  virtual std::string kind() const = 0;
  virtual bool communicates() const { return false; }
  // Runs on one trial. `eval_times` are on the trial's odometry grid,
  // ascending, starting at 0; the belief at t is the one after every event
  // with time <= t.
  virtual EstimatorOutput Run(const datasets::Sim2dTrial& trial,
                              const std::vector<double>& eval_times) const = 0;
};

// Evaluation times 0, 1/rate, .., duration. Throws std::invalid_argument if
// the rate is not positive or does not divide the trial's odometry rate.
std::vector<double> EvaluationTimes(const datasets::Sim2dConfig& config, double rate_hz);

// Feeds the trial's events to on_event in order and calls on_evaluate(k)
// once every event with time <= eval_times[k] has been fed, for every k.
void Replay(const datasets::Sim2dTrial& trial, const std::vector<double>& eval_times,
            const std::function<void(const datasets::Event&)>& on_event,
            const std::function<void(int)>& on_evaluate);

// std::visit over an event's data with one lambda per alternative:
// std::visit(Overloaded{[](const datasets::Odometry&) {...}, ...}, event.data).
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ESTIMATOR_H_
