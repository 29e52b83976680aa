// The distributed protocol (ARCHITECTURE.md, "Data flow" and steps 4-6): the
// team's agents, the communication graph with its schedule, the transport
// and the consensus strategy, in one object that takes the team's
// time-ordered events and answers the agents' beliefs. The distributed
// estimators and the tests drive it; nothing else runs the loop.
//
// Events, each at a time t not older than the previous one:
//   OnInput(r, u, dt, t)        robot r's own input over (t - dt, t];
//   OnMeasurement(r, f, t)      robot r took measurement f (a factor over its
//                               own blocks, or also another robot's: an
//                               inter-robot measurement);
//   OnExchangeSlot(k, t)        the k-th exchange slot: the schedule's edge
//                               (CommGraph::EdgeOfSlot) exchanges.
// The rules:
//   - RMIs: before the first inter-robot measurement of an instant and
//     before an exchange, every robot sends the RMI of its inputs since its
//     previous one (nothing if it had none), received by every robot that
//     holds the sender (the paper's simulations: at each 50 Hz ranging
//     epoch);
//   - an exchange (i, j): both bring their neighbours to t, each sends its
//     strategy's message, both run direct consensus on the pair of decoded
//     messages; with passive listening, every other robot that holds part of
//     a message brings its neighbours to t and runs passive consensus on the
//     messages it holds part of (lower sender first).
//
// Each robot's side of these rules is a consensus::RobotProtocol
// (consensus/robot_protocol.h), the one a robot in a process of its own runs
// too; this object holds the team's and carries the messages between them.
//
// Contract: the constructor throws std::invalid_argument unless there is one
// agent per robot 1..N of the graph, in order, each over its full state in
// the graph. Events naming a robot outside 1..N (and every event after
// ReleaseAgents) throw std::invalid_argument; a measurement over a robot the
// agent does not hold is ignored (Agent::OnMeasurement). A message the
// transport cannot deliver (Transport::Send throws std::invalid_argument: a
// message its codec cannot decode) is counted in rejected() as
// "rmi/undecodable" or "consensus/undecodable" and dropped; an exchange
// with such a message does not happen. A delivery the transport loses
// (consensus/lossy_transport.h) is counted there (TransportStats::lost): a
// robot that misses an RMI brings the sender's blocks forward with a zero
// RMI at the next one it gets (Agent::OnRmi), a robot of an exchange that
// misses its partner's message does not fuse (the partner may), and a
// listener fuses the messages that reached it.
#ifndef DCLIPSE_CONSENSUS_PROTOCOL_H_
#define DCLIPSE_CONSENSUS_PROTOCOL_H_

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "consensus/agent.h"
#include "consensus/comm_graph.h"
#include "consensus/robot_protocol.h"
#include "consensus/strategy.h"
#include "consensus/transport.h"
#include "factors/factor.h"

namespace dclipse::consensus {

class Protocol {
 public:
  Protocol(CommGraph graph, std::vector<Agent> agents, std::unique_ptr<ConsensusStrategy> strategy,
           std::unique_ptr<Transport> transport, ProtocolOptions options = {});

  void OnInput(int robot, const Input& u, double dt, double t);
  void OnMeasurement(int robot, const factors::Factor& factor, double t);
  void OnExchangeSlot(long slot, double t);

  const CommGraph& graph() const { return graph_; }
  const std::vector<Agent>& agents() const { return agents_; }
  const Agent& agent(int robot) const { return agents_[Index(robot)]; }
  const Transport& transport() const { return *transport_; }
  // Exchanges run so far.
  long exchanges() const { return exchanges_; }
  // Wall time spent in them so far (catching up, messages, direct and
  // passive fusion), s: the share of consensus in a run.
  double exchange_seconds() const { return exchange_seconds_; }
  // The protocol's own rejections, "kind/reason" (the agents count theirs).
  const std::map<std::string, long>& rejected() const { return rejected_; }
  // Ends the protocol and hands its agents out (e.g. to test a strategy on
  // agents that ran it).
  std::vector<Agent> ReleaseAgents() && { return std::move(agents_); }

 private:
  size_t Index(int robot) const;
  void SendRmis(double t);
  void Exchange(const Edge& edge, double t);
  void Reject(const std::string& key, const std::string& detail);

  CommGraph graph_;
  std::vector<Agent> agents_;
  std::vector<RobotProtocol> robots_;  // agent k's rules at k
  std::unique_ptr<Transport> transport_;
  long exchanges_ = 0;
  double exchange_seconds_ = 0.0;
  std::map<std::string, long> rejected_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_PROTOCOL_H_
