// The distributed estimators on the 2D simulator: one consensus::Agent per
// robot over its full state (CommGraph::FullState), driven by the trial's
// events:
//   odometry        -> the robot's own agent;
//   each 50 Hz range epoch (and each exchange) starts with every robot
//                      broadcasting its RMI since its previous broadcast,
//                      received by every robot that holds the sender;
//   range           -> robot i, and robot j if it heard it;
//   GPS             -> the equipped robot;
//   comm tick (i,j) -> both send their consensus message (the strategy's),
//                      direct consensus on both, and, with passive listening,
//                      passive consensus on every other robot that holds part
//                      of a message.
// Observers 1..N report their belief of every robot of their full state.
// Names: proposed, proposed_no_passive, sota, sota_no_passive.
#ifndef DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_
#define DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_

#include <memory>
#include <string>
#include <vector>

#include "consensus/agent.h"
#include "consensus/ci.h"
#include "experiments/estimator.h"

namespace dclipse::experiments {

enum class Method { kProposed, kSota };

struct DistributedOptions {
  Method method = Method::kProposed;
  bool passive_listening = true;
  consensus::CiOptions ci;    // proposed: the paper's simulations minimize the trace
  double sota_weight = 0.99;  // SoTA: handset CI weight
  filters::EkfOptions ekf;
};

class DistributedEstimator final : public Estimator2d {
 public:
  DistributedEstimator(std::string name, DistributedOptions options);
  // The four of the paper: "proposed", "proposed_no_passive", "sota",
  // "sota_no_passive"; throws std::invalid_argument for another name.
  static std::unique_ptr<DistributedEstimator> Make(const std::string& name,
                                                    const consensus::CiOptions& ci,
                                                    const filters::EkfOptions& ekf);

  std::string name() const override { return name_; }
  std::string kind() const override { return "distributed"; }
  bool communicates() const override { return true; }
  EstimatorOutput Run(const datasets::Sim2dTrial& trial,
                      const std::vector<double>& eval_times) const override;

 private:
  std::string name_;
  DistributedOptions options_;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_
