// The optimization-based agent (the paper's conclusion: "extending the
// framework to an optimization-based approach"): a fixed-lag smoother over
// the agent's full state X_i on a window of time nodes, in one Ceres
// problem kept across the steps between consensus events (nodes added and
// marginalized as the window slides; restarted by a consensus, below;
// filters::FactorGraph), with the factors the EKF and the batch use:
//
//   each robot r of X_i has a chain of nodes X_r^k, created when its blocks
//   move: the own robot's when a factor needs its state (its own inputs
//   since its last node are one RMI, RobotModel::RmiFactors, eq. local_odom
//   preintegrated), a neighbour's at the end of each RMI it sends or of a
//   zero RMI (eq. neigh_odom); between consecutive nodes the RMI's
//   factors; a measurement (eq. local_sensing, eq. inter_robot_measurement)
//   a factor over the latest nodes of the robots it involves; and a Prior
//   that holds what was marginalized.
//
// Nodes on the grid t = k / node_rate_hz are key nodes; each robot keeps
// its last `nodes` (K) key nodes. A node off the grid (an RMI or a
// measurement between grid times) is marginalized when the robot's next
// node comes, the oldest key node when a robot has K + 1. Marginalization
// is FactorGraph::Marginalize: the Schur complement of the linearized
// factors that involve the node, a factors::LinearizedPrior over their
// other variables. Its remedy for the inconsistency that relinearizing
// marginalized information causes is first-estimate Jacobians: the prior
// keeps its linearization point and its Jacobian there wherever the
// variables move, so that the information it holds is never re-derived at
// another point; the factors still in the window relinearize.
//
// The window is solved (Gauss-Newton, at most max_iterations) when its
// belief is asked for or a node is marginalized after factors were added.
// Its belief is the latest node of every robot with their joint covariance
// (J^T J)^-1, and a marginalization the Schur complement, with each factor
// linearized where the solve's last iteration linearized it (moved along
// that step to the solution, FactorGraph's first-estimate linearization),
// a factor added since at the current values. At convergence that is the
// solution, to within the last step; with one iteration it is the EKF's
// convention (the update's Jacobians at the prediction, the propagation's
// at the updated mean), so that a window of one node and one iteration is
// the EKF (the EKF/one-step-GN equivalence).
// Measurements are gated as the EKF's (filters::GateThresholds): the NIS
// of the residual at the current values against H P H^T + R, P the
// window's covariance of the blocks the factor involves, as it was before
// the measurements of the same nodes (one covariance for them all).
//
// Consensus. The consensus strategies replace the belief of the shared
// blocks S by the consensus distribution q(S) (eq. prop_consensus) and
// recondition the unique blocks U on it: with the window's belief
// p(S, U) = p(S) p(U | S) (eq. joint_density, eq. conditional_dist), the new
// belief is q(S) p(U | S). In the window, p(S) is the marginal of every
// factor that reaches S through the chain, and removing it, p(X) / p(S),
// adds the information P*_S^-1 - P_S^-1, which is indefinite in general
// (the partner knows some directions better, others worse) and is no sum
// of squares. The division is exact only on the linearized window: its
// marginal at the latest nodes is Full(), the Schur complement of all the
// rest. So SetBelief(q(S) p(U | S)) (the strategies' reconditioning,
// eq. exp_unique, of Full()) marginalizes the window to the latest nodes
// and restarts it from the new belief as its Prior. The consensus' shared
// blocks are not counted twice, the unique blocks move as reconditioning
// moves them, and the window relinearizes what comes after the exchange.
//
// Contract: as StateEstimator. The constructor throws
// std::invalid_argument for options out of range (nodes < 1,
// node_rate_hz <= 0, max_iterations < 1) or a belief that
// filters::Ekf would refuse. Update throws std::invalid_argument for a
// factor over a block the state does not hold (nothing changes), ApplyRmi
// for the own robot (its blocks move with its inputs).
#ifndef DCLIPSE_CONSENSUS_WINDOW_ESTIMATOR_H_
#define DCLIPSE_CONSENSUS_WINDOW_ESTIMATOR_H_

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "consensus/messages.h"
#include "consensus/robot_model.h"
#include "consensus/state_estimator.h"
#include "filters/ekf.h"
#include "filters/factor_graph.h"

namespace dclipse::consensus {

struct WindowOptions {
  int nodes = 10;              // K: the key nodes each robot keeps
  double node_rate_hz = 50.0;  // the key nodes' grid, t = k / rate
  int max_iterations = 10;     // Gauss-Newton iterations per solve
};

class WindowEstimator final : public StateEstimator {
 public:
  // `id`: the agent's robot; `initial`: its full state's belief at t = 0
  // (keys at step 0, robots' blocks as `models` name them); `gates`: the
  // gate probabilities (EkfOptions'; its time tolerance too).
  WindowEstimator(int id, const filters::Belief& initial, TeamModels models, WindowOptions options,
                  filters::EkfOptions gates);

  const lie::CompositeState& state() const override;
  double time() const override { return time_; }
  bool Propagate(const RobotModel& model, int robot, const Input& u, double dt, double t) override;
  bool ApplyRmi(const RobotModel& model, int robot, const Rmi& rmi) override;
  filters::UpdateResult Update(const factors::Factor& factor, double t) override;
  filters::Belief Marginal(const std::vector<lie::BlockKey>& keys) const override;
  filters::Belief Full() const override;
  void SetBelief(const filters::Belief& belief) override;
  const std::map<std::string, long>& rejected() const override { return rejected_; }

  // The nodes in the window now, over all robots (a node per robot's
  // blocks at one time), and the Ceres solves so far.
  int num_nodes() const;
  long solves() const { return solves_; }

 private:
  struct Node {
    int step;
    double time;
    bool key;  // on the grid
  };
  // One robot's chain in the window.
  struct Track {
    int robot;
    std::vector<lie::BlockKey> keys;  // its blocks' keys at step 0
    std::deque<Node> nodes;           // oldest first; the last is its latest
  };

  Track& TrackOf(int robot);
  const Track& TrackOf(int robot) const;
  // The keys of robot blocks at `step`.
  static std::vector<lie::BlockKey> AtStep(const std::vector<lie::BlockKey>& keys, int step);
  // Adds a node for the track at time t with the values `values` (in the
  // track's key order) and the RMI's factors from its latest node; then
  // marginalizes what the window no longer keeps.
  void AddNode(Track& track, double t, const std::vector<lie::BlockValue>& values, const Rmi& rmi);
  void Slide(Track& track);
  // The own inputs since the own latest node, as a node (nothing if none).
  void FlushOwn();
  // Solves the window if factors came since the last solve, and refreshes
  // state_.
  void Refresh() const;
  // The latest nodes' keys of the given step-0 keys.
  std::vector<lie::BlockKey> Latest(const std::vector<lie::BlockKey>& keys) const;
  // The window's joint covariance of the latest nodes of `keys`.
  Eigen::MatrixXd Covariance(const std::vector<lie::BlockKey>& keys) const;
  // Restarts the window from a belief of its latest blocks.
  void Restart(const filters::Belief& belief);
  bool Gate(const factors::Factor& at_nodes, filters::UpdateResult& result);
  void Count(const std::string& type, const std::string& reason, const std::string& detail);
  bool IsKeyTime(double t) const;

  int id_;
  TeamModels models_;
  WindowOptions options_;
  filters::EkfOptions gate_options_;
  filters::GateThresholds gates_;
  // Mutable: asking for the belief creates the own pending node and
  // solves, which changes no belief, only when the work is done.
  mutable std::unique_ptr<filters::FactorGraph> graph_;
  mutable std::vector<Track> tracks_;  // in the state's robot order
  mutable lie::CompositeState state_;
  mutable std::unique_ptr<RmiPreintegrator> own_motion_;  // since the own latest node
  mutable bool dirty_ = false;                            // factors came since the last solve
  // The latest nodes' covariance for the gate (empty: not computed since
  // the last node, solve or restart).
  mutable Eigen::MatrixXd gate_covariance_;
  // Where the last Gauss-Newton iteration linearized its factors (empty:
  // at the current values); FactorGraph's first-estimate linearization.
  mutable filters::FactorGraph::Values linearization_point_;
  mutable long solves_ = 0;
  mutable int next_step_ = 1;
  double own_time_ = 0.0;  // of the last own input
  double time_ = 0.0;
  std::map<std::string, long> rejected_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_WINDOW_ESTIMATOR_H_
