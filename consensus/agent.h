// One robot of a distributed estimator (ARCHITECTURE.md, "Data flow"): an
// on-manifold EKF over its full state X_i (itself and its one-hop
// neighbours, planar SE(2) poses, blocks (r, 0)), propagated with its own
// odometry and with the RMIs its neighbours broadcast, updated with its own
// GPS and its inter-robot ranges with neighbours, and changed by consensus
// (consensus/strategy.h) on scheduled and overheard exchanges.
//
// Time: the agent's own block is at the time of its last odometry; a
// neighbour's block at the end of the last RMI applied to it. CatchUp(t)
// brings every neighbour block to t with the zero RMI (the paper: a block
// brought to time t without an RMI), which the simulation needs only if an
// RMI is missing.
//
// Bad input: an RMI or a belief message from an id outside the team, over a
// block the agent does not hold, with non-finite values or a covariance
// that is not symmetric positive definite, or older than the agent's state
// is rejected: counted in rejected() as "rmi/<reason>" or
// "consensus/<reason>", logged, and the estimate is left unchanged.
#ifndef DCLIPSE_CONSENSUS_AGENT_H_
#define DCLIPSE_CONSENSUS_AGENT_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "consensus/messages.h"
#include "datasets/sim2d.h"
#include "filters/ekf.h"
#include "filters/preintegration.h"
#include "filters/unicycle.h"

namespace dclipse::consensus {

struct AgentOptions {
  filters::EkfOptions ekf;
  // Per-second variance of a neighbour's unknown motion for the zero RMI,
  // tangent [heading, x, y].
  Eigen::Vector3d zero_rmi_variance_rate = Eigen::Vector3d(4.0, 1.69, 1.69);
};

class Agent {
 public:
  // `robots`: the full state, ascending, including `id`; `initial` is the
  // shared initial belief over exactly those robots' poses (in that order).
  Agent(int id, int num_robots, std::vector<int> robots, const filters::Belief& initial,
        const filters::UnicycleModel& model, const datasets::Sim2dConfig& sensors,
        AgentOptions options = {});

  int id() const { return id_; }
  int num_robots() const { return num_robots_; }
  const std::vector<int>& robots() const { return robots_; }
  bool Holds(int robot) const;
  const filters::Ekf& ekf() const { return ekf_; }
  // The time of the most recent block (the agent's own).
  double time() const { return ekf_.time(); }
  double BlockTime(int robot) const;

  // Own odometry over (t - dt, t]: propagates the own block and adds the
  // step to the RMI being preintegrated.
  void OnOdometry(const datasets::Odometry& odometry, double t);
  // The RMI since the previous one (nothing if no step since), restarting
  // the preintegration at t.
  std::optional<RmiMessage> TakeRmi(double t);
  // A neighbour's RMI: propagates its block (after bringing it to the RMI's
  // start with the zero RMI if there is a gap). Returns false if rejected.
  bool OnRmi(const RmiMessage& message);
  // A range this agent heard: used if it involves the agent and a robot it
  // holds (after bringing that block to t).
  void OnRange(const datasets::RangeMeasurement& range, double t);
  void OnGps(const datasets::GpsMeasurement& gps, double t);
  void CatchUp(double t);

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
  // A neighbour block brought to t with the zero RMI (nothing if it is at t
  // already, or it is the agent's own block).
  void BringForward(int robot, double t);
  // False (counted by the filter) if the filter refuses the propagation.
  bool PropagateWithRmi(int robot, const filters::Se2Rmi& rmi);

  int id_;
  int num_robots_;
  std::vector<int> robots_;
  filters::Ekf ekf_;
  filters::UnicycleModel model_;
  datasets::Sim2dConfig sensors_;
  AgentOptions options_;
  filters::UnicyclePreintegrator preintegrator_;
  std::map<int, double> block_time_;
  std::map<std::string, long> rejected_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_AGENT_H_
