// The distributed estimators on any trial (experiments/trial.h): one
// consensus::Agent per robot over its full state (CommGraph::FullState of
// the trial's graph), all of them in one consensus::Protocol (which owns the
// rules: RMI broadcasts, exchanges, passive listening), fed the trial's
// events:
//   input             -> the robot's own input;
//   measurement       -> a measurement of each robot that has it;
//   exchange slot k   -> the schedule's k-th exchange.
// Observers 1..N report their belief of every robot of their full state; a
// neighbour's belief is current only where its RMI arrived (at inter-robot
// measurements and exchanges), so Run throws std::invalid_argument if an
// evaluation time finds a belief at another time.
// Names: proposed, proposed_no_passive, sota, sota_no_passive, and
// proposed_window (the proposed method, each agent a fixed-lag smoother).
#ifndef DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_
#define DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "consensus/agent.h"
#include "consensus/ci.h"
#include "consensus/comm_graph.h"
#include "consensus/lossy_transport.h"
#include "consensus/protocol.h"
#include "consensus/strategy.h"
#include "consensus/window_estimator.h"
#include "experiments/estimator.h"

namespace dclipse::experiments {

enum class Method { kProposed, kSota };
// How the robots' messages travel: the in-process bus (consensus/bus.h) or
// Cyclone DDS with every robot a node in this process (comm/dds_transport.h;
// the same results to the bit, slower).
enum class TransportKind { kBus, kDds };
TransportKind ParseTransportKind(const std::string& text);

struct DistributedOptions {
  Method method = Method::kProposed;
  bool passive_listening = true;
  consensus::CiOptions ci;            // proposed: the paper's simulations minimize the trace
  consensus::PassiveOptions passive;  // proposed: how a listener fuses (consensus/strategy.h)
  double sota_weight = 0.99;          // SoTA: handset CI weight
  filters::EkfOptions ekf;
  // Each delivery (a message to one receiver) lost with these probabilities
  // (consensus/lossy_transport.h), drawn from the trial's key; 0: no loss.
  consensus::LossProbabilities message_loss;
  // Each delivery delayed (consensus/lossy_transport.h); late: lost.
  consensus::DelayModel message_delay;
  TransportKind transport = TransportKind::kBus;
  // Set: every agent keeps its belief in a fixed-lag smoother
  // (consensus/window_estimator.h) instead of the EKF.
  std::optional<consensus::WindowOptions> window;
};

// One agent per robot of the trial's team over its full state in `graph`,
// each starting from the trial's shared initial belief, with the trial's
// robot model.
std::vector<consensus::Agent> MakeAgents(const Trial& trial, const consensus::CommGraph& graph,
                                         const consensus::AgentOptions& options);

// Hands one event to the protocol (the mapping above).
void Deliver(const TeamEvent& event, consensus::Protocol& protocol);

class DistributedEstimator final : public Estimator {
 public:
  DistributedEstimator(std::string name, DistributedOptions options);
  // The four of the paper: "proposed", "proposed_no_passive", "sota",
  // "sota_no_passive", and "proposed_window" (with `window`); throws
  // std::invalid_argument for another name.
  static std::unique_ptr<DistributedEstimator> Make(
      const std::string& name, const consensus::CiOptions& ci, const filters::EkfOptions& ekf,
      const consensus::PassiveOptions& passive = {}, consensus::LossProbabilities message_loss = {},
      TransportKind transport = TransportKind::kBus, const consensus::WindowOptions& window = {},
      const consensus::DelayModel& message_delay = {});

  std::string name() const override { return name_; }
  std::string kind() const override { return "distributed"; }
  bool communicates() const override { return true; }
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

  // What Run gives every robot, for a robot that runs in a process of its
  // own (experiments/robot_process.h): the team's strategy, the agents' and
  // the protocol's options.
  std::unique_ptr<consensus::ConsensusStrategy> MakeStrategy(
      const consensus::CommGraph& graph) const;
  consensus::AgentOptions agent_options() const;
  consensus::ProtocolOptions protocol_options() const;
  // Whether its messages may be lost or late (DistributedOptions).
  bool lossy() const { return Lossy(); }
  const consensus::LossProbabilities& message_loss() const { return options_.message_loss; }
  const consensus::DelayModel& message_delay() const { return options_.message_delay; }
  // The belief of `agent` that is evaluated at t: its full belief, or, when
  // messages may be missed (lost at random, or in real time late), blocks
  // behind t brought forward (Agent::BeliefAt). Throws std::invalid_argument
  // if a block is past t, or behind t when no message may be missed.
  filters::Belief BeliefToEvaluate(const consensus::Agent& agent, double t,
                                   bool messages_may_be_missed) const;

 private:
  // The bus or DDS (one node per robot), behind a LossyTransport seeded from
  // the trial's key when messages are lost.
  std::unique_ptr<consensus::Transport> MakeTransport(const Trial& trial) const;
  bool Lossy() const {
    return options_.message_loss.rmi > 0.0 || options_.message_loss.consensus > 0.0 ||
           options_.message_delay.mean_s > 0.0;
  }

  std::string name_;
  DistributedOptions options_;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_DISTRIBUTED_H_
