// One robot of a distributed estimator (ARCHITECTURE.md, "Data flow"): a
// belief of its full state X_i (itself and its one-hop neighbours, each
// robot's blocks as its RobotModel names them), kept by an estimator
// (consensus/state_estimator.h: the paper's EKF, or a fixed-lag smoother),
// propagated with its own inputs and with the RMIs its neighbours
// broadcast, updated with the measurements it takes (factors over its own
// blocks and, for inter-robot measurements, a neighbour's), and changed by
// consensus (consensus/strategy.h) on scheduled and overheard exchanges.
// Which events reach which agent, and when RMIs are sent, is the protocol's
// (consensus/protocol.h).
//
// Time: the agent's own blocks are at the time of its last input; a
// neighbour's at the end of the last RMI applied to it. CatchUp(t) brings
// every neighbour to t with the zero RMI (the paper: a block brought to time
// t without an RMI), which the simulation needs only if an RMI is missing.
//
// Bad input: an RMI or a belief message from an id outside the team, over a
// block the agent does not hold, with non-finite values or a covariance
// that is not symmetric positive definite, of another robot kind, ending
// after its broadcast or older than the agent's state is rejected: counted
// in rejected() as "rmi/<reason>" or
// "consensus/<reason>", logged, and the estimate is left unchanged. A bad
// measurement is rejected and counted by the estimator (filters/ekf.h).
#ifndef DCLIPSE_CONSENSUS_AGENT_H_
#define DCLIPSE_CONSENSUS_AGENT_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "consensus/messages.h"
#include "consensus/robot_model.h"
#include "consensus/state_estimator.h"
#include "consensus/window_estimator.h"
#include "factors/factor.h"
#include "filters/ekf.h"

namespace dclipse::consensus {

// Timestamps from k / rate round differently; closer than this is the same
// instant (the agent's and the protocol's time comparisons).
constexpr double kSameInstant = 1e-9;

struct AgentOptions {
  // The EKF's gates, for the smoother's too.
  filters::EkfOptions ekf;
  // Set: the belief is kept by a fixed-lag smoother over these nodes
  // (WindowEstimator) instead of the EKF.
  std::optional<WindowOptions> window;
};

class Agent {
 public:
  // `robots`: the full state, ascending, including `id`; `initial` is the
  // shared initial belief over exactly those robots' blocks (in that order);
  // `models`: every robot's of the team (robot r's at r - 1, the team's size
  // N = models.size()), all of one kind: the agent propagates itself with its
  // own, and brings a neighbour forward with the zero RMI of the neighbour's.
  Agent(int id, std::vector<int> robots, const filters::Belief& initial, TeamModels models,
        AgentOptions options = {});

  int id() const { return id_; }
  int num_robots() const { return static_cast<int>(models_.size()); }
  const std::vector<int>& robots() const { return robots_; }
  bool Holds(int robot) const;
  const StateEstimator& estimator() const { return *estimator_; }
  // The time of the most recent block (the agent's own).
  double time() const { return estimator_->time(); }
  double BlockTime(int robot) const;

  // Own input u held over (t - dt, t]: propagates the own blocks and adds
  // the step to the RMI being preintegrated (neither if u or dt is not
  // finite or dt <= 0, counted as "input/non_finite", nor if the estimator
  // refuses it, e.g. a t older than its time, counted by it).
  void OnInput(const Input& u, double dt, double t);
  // The RMI since the previous one (nothing if no step since), broadcast at
  // t; the next one starts at the own blocks' time.
  std::optional<RmiMessage> TakeRmi(double t);
  // A neighbour's RMI: propagates its block (after bringing it to the RMI's
  // start with the zero RMI if there is a gap). Returns false if rejected.
  bool OnRmi(const RmiMessage& message);
  // A measurement the agent took at t: an EKF update with the factor, after
  // bringing the other robots' blocks it involves to t. Returns false, and
  // changes nothing, if it involves a robot the agent does not hold (a
  // range to a robot outside its full state carries nothing it estimates).
  bool OnMeasurement(const factors::Factor& factor, double t);
  void CatchUp(double t);
  // The full belief at time t, the agent unchanged: blocks behind t (a
  // neighbour whose RMI was lost) brought forward by zero RMIs, as
  // CatchUp(t) would with the EKF (on an EKF started from the belief); an
  // estimate to evaluate at t.
  filters::Belief BeliefAt(double t) const;

  // The belief over some held robots (ascending) and over all of them.
  filters::Belief Marginal(const std::vector<int>& robots) const;
  filters::Belief FullBelief() const;
  // Replaces the belief (same layout as FullBelief()).
  void SetBelief(const filters::Belief& belief);
  // An EKF update with any factor over held blocks (the SoTA's consensus
  // pseudomeasurement); gated and checked like every update.
  filters::UpdateResult ApplyUpdate(const factors::Factor& factor, double t);

  // A message's problem for this agent ("" if none): receiver-independent
  // checks, then `require_held` (every block held) and the time.
  MessageProblem Inspect(const SharedStateMessage& message, bool require_held) const;
  void Reject(const std::string& kind, const MessageProblem& problem);

  // Rejections of this agent and of its filter, "type/reason".
  std::map<std::string, long> rejected() const;

 private:
  // The zero RMI that brings a neighbour's blocks from their time to t;
  // none for the agent's own or a block not behind t.
  std::optional<Rmi> ZeroRmiTo(int robot, double t) const;
  // A neighbour block brought to t with the zero RMI (nothing if it is at t
  // already, or it is the agent's own block).
  void BringForward(int robot, double t);
  // False (counted by the estimator) if it refuses the propagation.
  bool PropagateWithRmi(int robot, const Rmi& rmi);
  std::vector<lie::BlockKey> Keys(const std::vector<int>& robots) const;

  int id_;
  std::vector<int> robots_;
  std::unique_ptr<StateEstimator> estimator_;
  // Throws std::out_of_range for a robot outside the team.
  const RobotModel& Model(int robot) const { return *models_.at(robot - 1); }

  TeamModels models_;
  std::unique_ptr<RmiPreintegrator> preintegrator_;
  std::map<int, double> block_time_;
  std::map<std::string, long> rejected_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_AGENT_H_
