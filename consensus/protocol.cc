#include "consensus/protocol.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glog/logging.h>

namespace dclipse::consensus {
namespace {

template <class Message>
bool Reached(const Delivery<Message>& delivery, int robot) {
  return std::find(delivery.receivers.begin(), delivery.receivers.end(), robot) !=
         delivery.receivers.end();
}

}  // namespace

Protocol::Protocol(CommGraph graph, std::vector<Agent> agents,
                   std::unique_ptr<ConsensusStrategy> strategy,
                   std::unique_ptr<Transport> transport, ProtocolOptions options)
    : graph_(std::move(graph)), agents_(std::move(agents)), transport_(std::move(transport)) {
  if (strategy == nullptr || transport_ == nullptr) {
    throw std::invalid_argument("Protocol: a strategy and a transport are required");
  }
  if (static_cast<int>(agents_.size()) != graph_.num_robots()) {
    throw std::invalid_argument("Protocol: " + std::to_string(agents_.size()) + " agents for " +
                                std::to_string(graph_.num_robots()) + " robots");
  }
  for (size_t k = 0; k < agents_.size(); ++k) {
    const Agent& agent = agents_[k];
    if (agent.id() != static_cast<int>(k) + 1) {
      throw std::invalid_argument("Protocol: agent " + std::to_string(k + 1) + " has id " +
                                  std::to_string(agent.id()));
    }
    if (agent.num_robots() != graph_.num_robots() ||
        agent.robots() != graph_.FullState(agent.id())) {
      throw std::invalid_argument("Protocol: agent " + std::to_string(agent.id()) +
                                  " does not hold its full state in the graph");
    }
  }
  const std::shared_ptr<const ConsensusStrategy> shared(std::move(strategy));
  for (const Agent& agent : agents_) robots_.emplace_back(agent.id(), graph_, shared, options);
}

size_t Protocol::Index(int robot) const {
  // agents_ is empty once released: every event throws then.
  if (robot < 1 || robot > static_cast<int>(agents_.size())) {
    throw std::invalid_argument("Protocol: robot " + std::to_string(robot) + " is outside 1.." +
                                std::to_string(agents_.size()));
  }
  return static_cast<size_t>(robot - 1);
}

void Protocol::Reject(const std::string& key, const std::string& detail) {
  ++rejected_[key];
  LOG_FIRST_N(WARNING, 20) << "Protocol: " << key << ": " << detail;
}

void Protocol::OnInput(int robot, const Input& u, double dt, double t) {
  agents_[Index(robot)].OnInput(u, dt, t);
}

void Protocol::OnMeasurement(int robot, const factors::Factor& factor, double t) {
  Agent& agent = agents_[Index(robot)];
  // An inter-robot measurement: neighbours' blocks current first.
  if (RobotProtocol::IsInterRobot(robot, factor)) SendRmis(t);
  agent.OnMeasurement(factor, t);
}

void Protocol::OnExchangeSlot(long slot, double t) {
  if (graph_.edges().empty()) return;
  const Edge& edge = graph_.EdgeOfSlot(slot);  // throws before anything is sent
  SendRmis(t);
  const auto start = std::chrono::steady_clock::now();
  Exchange(edge, t);
  exchange_seconds_ +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Protocol::SendRmis(double t) {
  // Every robot holds every round, so their round clocks agree.
  if (!robots_.front().RmiRoundDue(t)) return;
  for (size_t k = 0; k < agents_.size(); ++k) {
    const std::optional<RmiMessage> rmi = robots_[k].StartRmiRound(agents_[k], t);
    if (!rmi) continue;
    Delivery<RmiMessage> delivery;
    try {
      delivery = transport_->Send(*rmi, robots_[k].RmiReceivers());
    } catch (const std::invalid_argument& e) {
      Reject("rmi/undecodable", e.what());
      continue;
    }
    for (int receiver : delivery.receivers) agents_[Index(receiver)].OnRmi(delivery.message);
  }
}

void Protocol::Exchange(const Edge& edge, double t) {
  const auto [i, j] = edge;
  const SharedStateMessage out_a = robots_[Index(i)].Outgoing(agents_[Index(i)], j, t);
  const SharedStateMessage out_b = robots_[Index(j)].Outgoing(agents_[Index(j)], i, t);
  Delivery<SharedStateMessage> from_a, from_b;
  try {
    from_a = transport_->Send(out_a, robots_[Index(i)].ConsensusReceivers(out_a, j));
    from_b = transport_->Send(out_b, robots_[Index(j)].ConsensusReceivers(out_b, i));
  } catch (const std::invalid_argument& e) {
    // A message the receivers cannot decode: nobody fuses anything.
    Reject("consensus/undecodable", e.what());
    return;
  }
  ++exchanges_;
  // Each robot concludes the exchange with what reached it (a partner has
  // its own message as its receivers got it).
  for (size_t k = 0; k < agents_.size(); ++k) {
    const int id = agents_[k].id();
    const SharedStateMessage* heard_a = id == i || Reached(from_a, id) ? &from_a.message : nullptr;
    const SharedStateMessage* heard_b = id == j || Reached(from_b, id) ? &from_b.message : nullptr;
    robots_[k].OnExchange(agents_[k], edge, heard_a, heard_b, t);
  }
}

}  // namespace dclipse::consensus
