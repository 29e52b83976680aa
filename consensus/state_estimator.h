// How an agent (consensus/agent.h) keeps its belief of its full state X_i:
// the on-manifold EKF of the paper (EkfEstimator, below) or a fixed-lag
// smoother over the last K time nodes (WindowEstimator,
// consensus/window_estimator.h). The agent checks what reaches it, keeps
// the blocks' times and shares its RMIs; the estimator only estimates, so
// that the protocol and the consensus strategies run unchanged on either.
//
// The belief is over the agent's blocks with their keys at step 0 (the
// robots' RobotModel::Keys), each block at its own time: a robot's blocks
// at the end of the last input or RMI applied to them. Every consensus
// change of the belief goes through SetBelief, with the belief of the
// consensus' blocks replaced and the others reconditioned on it
// (consensus/recondition.h), which is how both estimators take consensus.
#ifndef DCLIPSE_CONSENSUS_STATE_ESTIMATOR_H_
#define DCLIPSE_CONSENSUS_STATE_ESTIMATOR_H_

#include <map>
#include <string>
#include <vector>

#include "consensus/messages.h"
#include "consensus/robot_model.h"
#include "factors/factor.h"
#include "filters/ekf.h"
#include "lie/composite.h"

namespace dclipse::consensus {

class StateEstimator {
 public:
  virtual ~StateEstimator() = default;

  // The blocks' means, each at its block's time (the smoother's: its
  // newest node's, moved by the own inputs since).
  virtual const lie::CompositeState& state() const = 0;
  // The newest block's time.
  virtual double time() const = 0;

  // The own input u of robot `robot` held over (t - dt, t], with its model.
  // False, and nothing changes, if the step is refused (counted).
  virtual bool Propagate(const RobotModel& model, int robot, const Input& u, double dt,
                         double t) = 0;
  // Robot `robot`'s blocks moved by its RMI (a neighbour's, or a zero RMI),
  // to EndTime(rmi). False, and nothing changes, if refused (counted).
  virtual bool ApplyRmi(const RobotModel& model, int robot, const Rmi& rmi) = 0;
  // A factor over held blocks, at their current times, taken at time t:
  // gated and checked as filters::Ekf::Update.
  virtual filters::UpdateResult Update(const factors::Factor& factor, double t) = 0;

  // The marginal belief of some blocks, and the whole belief.
  virtual filters::Belief Marginal(const std::vector<lie::BlockKey>& keys) const = 0;
  virtual filters::Belief Full() const = 0;
  // Replaces the belief (the layout of Full()); throws std::invalid_argument
  // as filters::Ekf::SetBelief.
  virtual void SetBelief(const filters::Belief& belief) = 0;

  // Rejections and gated updates, "type/reason".
  virtual const std::map<std::string, long>& rejected() const = 0;
};

// The paper's estimator: filters::Ekf over the full state, propagated with
// the model's process model and RMIs (filters/propagation.h).
class EkfEstimator final : public StateEstimator {
 public:
  EkfEstimator(const filters::Belief& initial, double t0, const filters::EkfOptions& options);

  const lie::CompositeState& state() const override { return ekf_.state(); }
  double time() const override { return ekf_.time(); }
  bool Propagate(const RobotModel& model, int robot, const Input& u, double dt, double t) override;
  bool ApplyRmi(const RobotModel& model, int robot, const Rmi& rmi) override;
  filters::UpdateResult Update(const factors::Factor& factor, double t) override;
  filters::Belief Marginal(const std::vector<lie::BlockKey>& keys) const override;
  filters::Belief Full() const override;
  void SetBelief(const filters::Belief& belief) override;
  const std::map<std::string, long>& rejected() const override { return ekf_.stats().rejected; }

  const filters::Ekf& ekf() const { return ekf_; }

 private:
  filters::Ekf ekf_;
  filters::Propagation propagation_;  // reused from step to step
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_STATE_ESTIMATOR_H_
