#include "consensus/protocol.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glog/logging.h>

namespace dclipse::consensus {
namespace {

bool Overlaps(const Agent& agent, const SharedStateMessage& message) {
  for (int r : RobotsOf(message)) {
    if (agent.Holds(r)) return true;
  }
  return false;
}

template <class Message>
bool Reached(const Delivery<Message>& delivery, int robot) {
  return std::find(delivery.receivers.begin(), delivery.receivers.end(), robot) !=
         delivery.receivers.end();
}

}  // namespace

Protocol::Protocol(CommGraph graph, std::vector<Agent> agents,
                   std::unique_ptr<ConsensusStrategy> strategy,
                   std::unique_ptr<Transport> transport, ProtocolOptions options)
    : graph_(std::move(graph)),
      agents_(std::move(agents)),
      strategy_(std::move(strategy)),
      transport_(std::move(transport)),
      options_(options) {
  if (strategy_ == nullptr || transport_ == nullptr) {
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
  for (const factors::BlockSpec& spec : factor.blocks()) {
    if (spec.key.robot != robot) {
      SendRmis(t);  // an inter-robot measurement: neighbours' blocks current first
      break;
    }
  }
  agent.OnMeasurement(factor, t);
}

void Protocol::OnExchangeSlot(long slot, double t) {
  if (graph_.edges().empty()) return;
  const Edge& edge = graph_.EdgeOfSlot(slot);  // throws before anything is sent
  SendRmis(t);
  const auto start = std::chrono::steady_clock::now();
  Exchange(edge.first, edge.second, t);
  exchange_seconds_ +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Protocol::SendRmis(double t) {
  if (std::abs(t - last_rmi_time_) < kSameInstant) return;
  last_rmi_time_ = t;
  for (Agent& sender : agents_) {
    const std::optional<RmiMessage> rmi = sender.TakeRmi(t);
    if (!rmi) continue;
    std::vector<int> holders;
    for (const Agent& receiver : agents_) {
      if (receiver.id() != sender.id() && receiver.Holds(sender.id())) {
        holders.push_back(receiver.id());
      }
    }
    Delivery<RmiMessage> delivery;
    try {
      delivery = transport_->Send(*rmi, std::move(holders));
    } catch (const std::invalid_argument& e) {
      Reject("rmi/undecodable", e.what());
      continue;
    }
    for (int receiver : delivery.receivers) agents_[Index(receiver)].OnRmi(delivery.message);
  }
}

void Protocol::Exchange(int i, int j, double t) {
  Agent& a = agents_[Index(i)];
  Agent& b = agents_[Index(j)];
  a.CatchUp(t);
  b.CatchUp(t);
  const SharedStateMessage out_a = strategy_->Outgoing(a, j, t);
  const SharedStateMessage out_b = strategy_->Outgoing(b, i, t);
  Delivery<SharedStateMessage> from_a, from_b;
  try {
    from_a = transport_->Send(out_a, Receivers(out_a, j));
    from_b = transport_->Send(out_b, Receivers(out_b, i));
  } catch (const std::invalid_argument& e) {
    // A message the receivers cannot decode: nobody fuses anything.
    Reject("consensus/undecodable", e.what());
    return;
  }
  ++exchanges_;
  // Each robot fuses its own and its partner's (decoded) messages if the
  // partner's reached it; the listeners fuse what reached them.
  if (Reached(from_b, i)) strategy_->Direct(a, from_a.message, from_b.message);
  if (Reached(from_a, j)) strategy_->Direct(b, from_b.message, from_a.message);
  if (!options_.passive_listening) return;
  const Delivery<SharedStateMessage>& first = i < j ? from_a : from_b;
  const Delivery<SharedStateMessage>& second = i < j ? from_b : from_a;
  for (Agent& listener : agents_) {
    if (listener.id() == i || listener.id() == j) continue;
    std::vector<SharedStateMessage> heard;
    for (const Delivery<SharedStateMessage>* delivery : {&first, &second}) {
      if (Reached(*delivery, listener.id())) heard.push_back(delivery->message);
    }
    if (heard.empty()) continue;
    listener.CatchUp(t);
    strategy_->Passive(listener, heard);
  }
}

std::vector<int> Protocol::Receivers(const SharedStateMessage& message, int partner) const {
  std::vector<int> receivers{partner};
  if (!options_.passive_listening) return receivers;
  for (const Agent& listener : agents_) {
    const int id = listener.id();
    if (id != message.sender && id != partner && Overlaps(listener, message)) {
      receivers.push_back(id);
    }
  }
  return receivers;
}

}  // namespace dclipse::consensus
