#include "consensus/strategy.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "consensus/recondition.h"
#include "consensus/shared_state.h"
#include "factors/prior.h"

namespace dclipse::consensus {
namespace {

SharedStateMessage MessageOf(const Agent& sender, int partner, double t, filters::Belief belief) {
  SharedStateMessage message;
  message.sender = sender.id();
  message.partner = partner;
  message.time = t;
  message.mean = std::move(belief.mean);
  message.covariance = std::move(belief.covariance);
  return message;
}

// A partner's message of a direct exchange: valid for the agent, from the
// robot the agent sent to, and addressed to the agent.
MessageProblem CheckPartner(const Agent& agent, const SharedStateMessage& sent,
                            const SharedStateMessage& received, bool require_held) {
  MessageProblem problem = agent.Inspect(received, require_held);
  if (problem.ok() && (received.sender != sent.partner || received.partner != agent.id())) {
    problem = {"malformed", "message from " + std::to_string(received.sender) + " to " +
                                std::to_string(received.partner) + " in agent " +
                                std::to_string(agent.id()) + "'s exchange with " +
                                std::to_string(sent.partner)};
  }
  return problem;
}

// The overheard messages that pass the agent's checks; the others are
// rejected (counted).
std::vector<const SharedStateMessage*> Usable(Agent& agent,
                                              const std::vector<SharedStateMessage>& heard) {
  std::vector<const SharedStateMessage*> usable;
  for (const SharedStateMessage& message : heard) {
    const MessageProblem problem = agent.Inspect(message, /*require_held=*/false);
    if (problem.ok()) {
      usable.push_back(&message);
    } else {
      agent.Reject("consensus", problem);
    }
  }
  return usable;
}

filters::Belief BeliefOf(const SharedStateMessage& message) {
  return {message.mean, message.covariance};
}

// The marginal of a belief over the blocks of some robots.
filters::Belief MarginalOver(const filters::Belief& belief, const std::vector<int>& robots) {
  const Partition partition = MakePartition(belief.mean, robots);
  return {belief.mean.Subset(partition.shared_keys),
          belief.covariance(partition.shared_indices, partition.shared_indices)};
}

}  // namespace

std::vector<int> RobotsOf(const SharedStateMessage& message) {
  std::vector<int> robots = message.mean.Robots();
  std::sort(robots.begin(), robots.end());
  robots.erase(std::unique(robots.begin(), robots.end()), robots.end());
  return robots;
}

PassiveFusion ParsePassiveFusion(const std::string& text) {
  for (PassiveFusion fusion :
       {PassiveFusion::kOverlap, PassiveFusion::kNeighboursOnly, PassiveFusion::kAdopt}) {
    if (text == ToString(fusion)) return fusion;
  }
  throw std::invalid_argument("unknown passive fusion \"" + text +
                              "\": expected overlap, neighbours_only or adopt");
}

std::string ToString(PassiveFusion fusion) {
  switch (fusion) {
    case PassiveFusion::kOverlap:
      return "overlap";
    case PassiveFusion::kNeighboursOnly:
      return "neighbours_only";
    case PassiveFusion::kAdopt:
      break;
  }
  return "adopt";
}

ProposedConsensus::ProposedConsensus(CommGraph graph, CiOptions ci, PassiveOptions passive,
                                     FusionOptions fusion)
    : graph_(std::move(graph)), ci_(ci), passive_(std::move(passive)), fusion_(fusion) {}

SharedStateMessage ProposedConsensus::Outgoing(const Agent& sender, int partner, double t) const {
  const std::vector<int> shared = Intersect(sender.robots(), graph_.FullState(partner));
  return MessageOf(sender, partner, t, sender.Marginal(shared));
}

filters::Belief ProposedConsensus::PairConsensus(const SharedStateMessage& a,
                                                 const SharedStateMessage& b) const {
  const SharedStateMessage& first = a.sender < b.sender ? a : b;
  const SharedStateMessage& second = a.sender < b.sender ? b : a;
  const double w = CiWeight(first.covariance, second.covariance, ci_);  // eq. CI
  return FuseBeliefs(
             {{first.mean, first.covariance / w}, {second.mean, second.covariance / (1.0 - w)}},
             fusion_)
      .fused;
}

void ProposedConsensus::FuseInto(Agent& agent, const filters::Belief& own,
                                 const filters::Belief& other, const CiOptions& ci) const {
  const double w = CiWeight(own.covariance, other.covariance, ci);
  const filters::Belief fused =
      FuseBeliefs({{own.mean, own.covariance / w}, {other.mean, other.covariance / (1.0 - w)}},
                  fusion_)
          .fused;
  agent.SetBelief(Recondition(agent.FullBelief(), own.mean.Keys(), fused));
}

void ProposedConsensus::Direct(Agent& agent, const SharedStateMessage& sent,
                               const SharedStateMessage& received) const {
  MessageProblem problem = CheckPartner(agent, sent, received, /*require_held=*/true);
  if (problem.ok() && !received.mean.SameLayout(sent.mean)) {
    problem = {"malformed", "the partner's shared state is not the agent's"};
  }
  if (!problem.ok()) {
    agent.Reject("consensus", problem);
    return;
  }
  const filters::Belief consensus = PairConsensus(sent, received);
  agent.SetBelief(Recondition(agent.FullBelief(), consensus.mean.Keys(), consensus));
}

void ProposedConsensus::Passive(Agent& agent, const std::vector<SharedStateMessage>& heard) const {
  const std::vector<const SharedStateMessage*> usable = Usable(agent, heard);
  if (usable.empty()) return;
  if (usable.size() == 2 &&
      (!usable[0]->mean.SameLayout(usable[1]->mean) || usable[0]->partner != usable[1]->sender ||
       usable[1]->partner != usable[0]->sender)) {
    agent.Reject("consensus", {"malformed", "the two overheard messages are not one exchange"});
    return;
  }
  // Both messages of the exchange: the pair's consensus; else the one heard.
  const filters::Belief pair =
      usable.size() == 2 ? PairConsensus(*usable[0], *usable[1]) : BeliefOf(*usable[0]);
  std::vector<int> overlap = Intersect(agent.robots(), RobotsOf(*usable[0]));
  if (passive_.fusion == PassiveFusion::kNeighboursOnly) {
    overlap.erase(std::remove(overlap.begin(), overlap.end(), agent.id()), overlap.end());
  }
  if (overlap.empty()) return;
  const filters::Belief heard_overlap = MarginalOver(pair, overlap);
  if (passive_.fusion == PassiveFusion::kAdopt) {
    agent.SetBelief(Recondition(agent.FullBelief(), heard_overlap.mean.Keys(), heard_overlap));
    return;
  }
  FuseInto(agent, agent.Marginal(overlap), heard_overlap, passive_.ci.value_or(ci_));
}

SotaConsensus::SotaConsensus(double weight) : weight_(weight) {
  if (!(weight > 0.0 && weight < 1.0)) {
    throw std::invalid_argument("SotaConsensus: the CI weight must be in (0, 1), got " +
                                std::to_string(weight));
  }
}

SharedStateMessage SotaConsensus::Outgoing(const Agent& sender, int partner, double t) const {
  return MessageOf(sender, partner, t, sender.FullBelief());
}

void SotaConsensus::Update(Agent& agent,
                           const std::vector<const SharedStateMessage*>& messages) const {
  // The overlaps first: an agent that holds none of the messages' blocks
  // keeps its belief, uninflated (the contract of Passive).
  std::vector<std::pair<const SharedStateMessage*, std::vector<int>>> overlaps;
  for (const SharedStateMessage* message : messages) {
    std::vector<int> shared = Intersect(agent.robots(), RobotsOf(*message));
    if (!shared.empty()) overlaps.emplace_back(message, std::move(shared));
  }
  if (overlaps.empty()) return;
  const filters::Belief before = agent.FullBelief();
  filters::Belief inflated = before;
  inflated.covariance /= weight_;
  agent.SetBelief(inflated);
  // The messages share the weight 1 - w, so that the weights of a
  // listener's fusion sum to one, as a covariance intersection's must
  // (w + n (1 - w) / n = 1; one message: the paper's 1 - w).
  const double message_weight = (1.0 - weight_) / static_cast<double>(overlaps.size());
  for (const auto& [message, shared] : overlaps) {
    const filters::Belief other = MarginalOver(BeliefOf(*message), shared);
    // y = X_jS, h(X_i) = X_iS, noise P_jS / w_j: the Prior factor's residual
    // X_iS (-) y (eq. consensus, Psi = 0).
    const factors::Prior pseudomeasurement(other.mean, other.covariance / message_weight);
    if (agent.ApplyUpdate(pseudomeasurement, message->time).status !=
        filters::UpdateStatus::kApplied) {
      // Counted by the filter; the exchange leaves the belief as it was.
      agent.SetBelief(before);
      return;
    }
  }
}

void SotaConsensus::Direct(Agent& agent, const SharedStateMessage& sent,
                           const SharedStateMessage& received) const {
  const MessageProblem problem = CheckPartner(agent, sent, received, /*require_held=*/false);
  if (!problem.ok()) {
    agent.Reject("consensus", problem);
    return;
  }
  Update(agent, {&received});
}

// One inflation per overheard exchange, as for the two robots of the pair,
// then a pseudomeasurement per message heard.
void SotaConsensus::Passive(Agent& agent, const std::vector<SharedStateMessage>& heard) const {
  const std::vector<const SharedStateMessage*> usable = Usable(agent, heard);
  if (!usable.empty()) Update(agent, usable);
}

}  // namespace dclipse::consensus
