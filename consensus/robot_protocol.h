// One robot's side of the distributed protocol (consensus/protocol.h has the
// rules): what robot `id` sends, to whom, and what it does with what reaches
// it. The team's Protocol runs one per agent in one process; a robot that
// runs as its own process (experiments/robot_process.h, `dclipse_robot`)
// runs its one, so that the rules are written once:
//
//   - RMIs: a round is due at an instant unless one was held at the same
//     instant (RmiRoundDue); in a round the robot takes the RMI of its
//     inputs since its previous one (StartRmiRound, nothing if it had none)
//     for every other robot that holds it (RmiReceivers); a received RMI
//     goes to the agent (OnRmi). Every robot of a team starts every round, so
//     their round clocks agree.
//   - An inter-robot measurement (IsInterRobot: a block of another robot)
//     asks for a round at its time before it is processed.
//   - An exchange (i, j) at t: each of i and j brings its neighbours to t and
//     sends its strategy's message (Outgoing) to the partner and, with
//     passive listening, to every other robot whose full state holds part
//     of it (ConsensusReceivers); then every robot concludes it with the
//     messages that reached it (OnExchange): a partner fuses directly if its
//     partner's message reached it, a listener that heard one or both brings
//     its neighbours to t and fuses passively (lower sender first).
//
// Who holds what is the graph's (CommGraph::FullState), which the agent's
// robots equal (the team's Protocol checks it). The object holds the rules
// and the round clock, not the agent: every call that changes a belief takes
// the agent. Contract: the constructor throws std::invalid_argument for a
// robot outside 1..N or no strategy; OnExchange throws std::invalid_argument
// if a partner of the exchange is not given its own message.
#ifndef DCLIPSE_CONSENSUS_ROBOT_PROTOCOL_H_
#define DCLIPSE_CONSENSUS_ROBOT_PROTOCOL_H_

#include <memory>
#include <optional>
#include <vector>

#include "consensus/agent.h"
#include "consensus/comm_graph.h"
#include "consensus/messages.h"
#include "consensus/strategy.h"
#include "factors/factor.h"

namespace dclipse::consensus {

struct ProtocolOptions {
  bool passive_listening = true;
};

class RobotProtocol {
 public:
  RobotProtocol(int id, const CommGraph& graph, std::shared_ptr<const ConsensusStrategy> strategy,
                ProtocolOptions options = {});

  int id() const { return id_; }

  // Whether `factor`, a measurement of robot `robot`, is an inter-robot one.
  static bool IsInterRobot(int robot, const factors::Factor& factor);

  bool RmiRoundDue(double t) const;
  // Holds the round at t (marks the instant) and takes the agent's RMI.
  std::optional<RmiMessage> StartRmiRound(Agent& agent, double t);
  const std::vector<int>& RmiReceivers() const { return rmi_receivers_; }

  // The agent's message for its exchange with `partner` at t, after
  // bringing its neighbours to t.
  SharedStateMessage Outgoing(Agent& agent, int partner, double t) const;
  std::vector<int> ConsensusReceivers(const SharedStateMessage& message, int partner) const;
  // The exchange of `edge` at t concluded; `from_first`/`from_second` are
  // edge.first's and edge.second's messages as they reached this robot
  // (a partner's own: the copy its receivers got), nullptr if not.
  void OnExchange(Agent& agent, const Edge& edge, const SharedStateMessage* from_first,
                  const SharedStateMessage* from_second, double t) const;

 private:
  int id_;
  std::vector<std::vector<int>> full_states_;  // robot r's at r - 1
  std::shared_ptr<const ConsensusStrategy> strategy_;
  ProtocolOptions options_;
  std::vector<int> rmi_receivers_;
  double last_rmi_time_ = -1.0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_ROBOT_PROTOCOL_H_
