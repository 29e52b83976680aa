#include "consensus/robot_protocol.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace dclipse::consensus {
namespace {

bool Contains(const std::vector<int>& robots, int robot) {
  for (int r : robots) {
    if (r == robot) return true;
  }
  return false;
}

}  // namespace

RobotProtocol::RobotProtocol(int id, const CommGraph& graph,
                             std::shared_ptr<const ConsensusStrategy> strategy,
                             ProtocolOptions options)
    : id_(id), strategy_(std::move(strategy)), options_(options) {
  if (id < 1 || id > graph.num_robots()) {
    throw std::invalid_argument("RobotProtocol: robot " + std::to_string(id) + " is outside 1.." +
                                std::to_string(graph.num_robots()));
  }
  if (strategy_ == nullptr) throw std::invalid_argument("RobotProtocol: a strategy is required");
  for (int r = 1; r <= graph.num_robots(); ++r) {
    full_states_.push_back(graph.FullState(r));
    if (r != id && Contains(full_states_.back(), id)) rmi_receivers_.push_back(r);
  }
}

bool RobotProtocol::IsInterRobot(int robot, const factors::Factor& factor) {
  for (const factors::BlockSpec& spec : factor.blocks()) {
    if (spec.key.robot != robot) return true;
  }
  return false;
}

bool RobotProtocol::RmiRoundDue(double t) const {
  return std::abs(t - last_rmi_time_) >= kSameInstant;
}

std::optional<RmiMessage> RobotProtocol::StartRmiRound(Agent& agent, double t) {
  last_rmi_time_ = t;
  return agent.TakeRmi(t);
}

SharedStateMessage RobotProtocol::Outgoing(Agent& agent, int partner, double t) const {
  agent.CatchUp(t);
  return strategy_->Outgoing(agent, partner, t);
}

std::vector<int> RobotProtocol::ConsensusReceivers(const SharedStateMessage& message,
                                                   int partner) const {
  std::vector<int> receivers{partner};
  if (!options_.passive_listening) return receivers;
  const std::vector<int> senders_robots = RobotsOf(message);
  for (int listener = 1; listener <= static_cast<int>(full_states_.size()); ++listener) {
    if (listener == message.sender || listener == partner) continue;
    for (int r : senders_robots) {
      if (Contains(full_states_[listener - 1], r)) {
        receivers.push_back(listener);
        break;
      }
    }
  }
  return receivers;
}

void RobotProtocol::OnExchange(Agent& agent, const Edge& edge, const SharedStateMessage* from_first,
                               const SharedStateMessage* from_second, double t) const {
  const bool first = id_ == edge.first;
  if (first || id_ == edge.second) {
    const SharedStateMessage* own = first ? from_first : from_second;
    const SharedStateMessage* partner = first ? from_second : from_first;
    if (own == nullptr) {
      throw std::invalid_argument("RobotProtocol: robot " + std::to_string(id_) +
                                  " concludes an exchange without its own message");
    }
    if (partner != nullptr) strategy_->Direct(agent, *own, *partner);
    return;
  }
  if (!options_.passive_listening) return;
  std::vector<SharedStateMessage> heard;
  const bool first_lower = edge.first < edge.second;
  for (const SharedStateMessage* message :
       {first_lower ? from_first : from_second, first_lower ? from_second : from_first}) {
    if (message != nullptr) heard.push_back(*message);
  }
  if (heard.empty()) return;
  agent.CatchUp(t);
  strategy_->Passive(agent, heard);
}

}  // namespace dclipse::consensus
