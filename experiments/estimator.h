// What every estimator produces on a trial, and the interface the Monte
// Carlo study drives: at each evaluation time, each observer's belief (mean
// and tangent covariance) of the pose block (r, 0) of each robot r it
// estimates. Observer 0 is a centralized estimator; observers 1..N are the
// robots of a distributed one.
#ifndef DCLIPSE_EXPERIMENTS_ESTIMATOR_H_
#define DCLIPSE_EXPERIMENTS_ESTIMATOR_H_

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "experiments/trial.h"
#include "lie/composite.h"

namespace dclipse::experiments {

// One observer's belief of one target's pose over the evaluation times.
struct TrackedBelief {
  int observer = 0;
  int target = 0;
  std::vector<lie::BlockValue> mean;        // one per evaluation time
  std::vector<Eigen::MatrixXd> covariance;  // in the pose's tangent space
};

struct CommunicationTotals {
  long messages = 0;              // broadcasts: RMIs and consensus messages
  long bytes = 0;                 // their serialized sizes
  long consensus_bytes = 0;       // of which consensus (shared-state) messages
  long deliveries_lost = 0;       // a message to one receiver (consensus/lossy_transport.h)
  long exchanges = 0;             // scheduled consensus exchanges
  double exchange_seconds = 0.0;  // wall time spent in them (consensus::Protocol)

  // Adds another's totals (a study's trials, a team's robot processes).
  CommunicationTotals& operator+=(const CommunicationTotals& other) {
    messages += other.messages;
    bytes += other.bytes;
    consensus_bytes += other.consensus_bytes;
    deliveries_lost += other.deliveries_lost;
    exchanges += other.exchanges;
    exchange_seconds += other.exchange_seconds;
    return *this;
  }
};

struct EstimatorOutput {
  std::vector<TrackedBelief> beliefs;  // sorted by (observer, target)
  CommunicationTotals communication;
  // Rejected, gated or dropped inputs, keyed "type/reason".
  std::map<std::string, long> rejected;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual std::string name() const = 0;
  // "centralized", "batch" or "distributed" (summary.json's "kind").
  virtual std::string kind() const = 0;
  virtual bool communicates() const { return false; }
  // Runs on one trial. `eval_times` are times of the trial's truth,
  // ascending, starting at 0; the belief at t is the one after every event
  // with time <= t.
  virtual EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const = 0;
};

// Appends the belief of the pose block of `target` held in (mean,
// covariance), a state over several robots' blocks, to `belief`.
void Record(const lie::CompositeState& mean, const Eigen::MatrixXd& covariance,
            TrackedBelief& belief);

// One TrackedBelief per target, for the given observer, with room for the
// evaluation times.
std::vector<TrackedBelief> EmptyBeliefs(int observer, const std::vector<int>& targets,
                                        size_t num_times);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ESTIMATOR_H_
