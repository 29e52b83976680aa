// Consensus strategies: what a robot broadcasts in a scheduled exchange and
// how it changes its belief with what it receives (direct consensus) or
// overhears (passive listening). The same Agent code serves both methods.
//
// ProposedConsensus (D-CLIPSE; ARCHITECTURE.md steps 1-4): robot i sends its
// belief of the pair's shared state S = X_i ∩ X_j. Both robots form the same
// consensus distribution of S from the two beliefs: CI weights w and 1 - w
// (consensus/ci), MLG fusion of the inflated beliefs (consensus/fusion),
// computed with the lower robot id's belief first so that the two robots
// agree to the last bit; each then reconditions its unique state
// (consensus/recondition). A listener r forms the same consensus from what
// it heard (both messages, or fuses with the one it heard), marginalizes it
// onto its overlap O = X_r ∩ S, and fuses it with its own belief of O
// exactly as a direct consensus (CI with its own weight, fusion,
// reconditioning of X_r \ O).
//
// SotaConsensus (Cossette et al. 2024 as the paper implements it;
// ARCHITECTURE.md step 6): robot i sends its full state. The receiver
// inflates its whole covariance P_i <- P_i / w and applies one EKF update
// with the pseudomeasurement y = X_jS of h(X_i) = X_iS, noise
// P_jS / (1 - w) + Psi (Psi = 0), S = X_i ∩ X_j. A listener inflates once
// per overheard exchange and applies the pseudomeasurement of every message
// it heard, over its overlap with the sender's state; the n messages heard
// share the weight 1 - w (noise P_jS n / (1 - w) each), so that the weights
// sum to one and the fusion is a covariance intersection (the paper is
// silent; with 1 - w each, two messages would weigh w + 2 (1 - w) > 1 and
// could be overconfident).
#ifndef DCLIPSE_CONSENSUS_STRATEGY_H_
#define DCLIPSE_CONSENSUS_STRATEGY_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "consensus/agent.h"
#include "consensus/ci.h"
#include "consensus/comm_graph.h"
#include "consensus/fusion.h"
#include "consensus/messages.h"

namespace dclipse::consensus {

class ConsensusStrategy {
 public:
  virtual ~ConsensusStrategy() = default;
  // What `sender` broadcasts for its exchange with `partner` at time t.
  virtual SharedStateMessage Outgoing(const Agent& sender, int partner, double t) const = 0;
  // Direct consensus: `agent` and the partner that sent `received` exchanged
  // `sent` and `received`. Rejects (counts) a bad message and changes
  // nothing then.
  virtual void Direct(Agent& agent, const SharedStateMessage& sent,
                      const SharedStateMessage& received) const = 0;
  // Passive consensus on the messages of an exchange `agent` overheard (one
  // or both, lower sender first); nothing if it holds none of their blocks.
  virtual void Passive(Agent& agent, const std::vector<SharedStateMessage>& heard) const = 0;
};

// How a proposed-method listener r fuses the pair consensus C over the
// shared state S it overheard (the paper, Sec. passive consensus, leaves the
// overlap and the weight open; README, "Where the paper ... leaves a choice"):
//   kOverlap         its belief of O = X_r ∩ S with C over O, CI with the
//                    listener's weight, then reconditioning of X_r \ O;
//   kNeighboursOnly  the same over O \ {r}: its own blocks move only through
//                    their correlation with the neighbours' (reconditioning);
//   kAdopt           C over O replaces its belief of O (no CI), then
//                    reconditioning of X_r \ O.
enum class PassiveFusion { kOverlap, kNeighboursOnly, kAdopt };

struct PassiveOptions {
  PassiveFusion fusion = PassiveFusion::kOverlap;
  // The listener's CI weight (kOverlap, kNeighboursOnly); empty: the method's.
  std::optional<CiOptions> ci;
};

// Parses "overlap", "neighbours_only" or "adopt"; throws
// std::invalid_argument naming the accepted forms otherwise.
PassiveFusion ParsePassiveFusion(const std::string& text);
std::string ToString(PassiveFusion fusion);

class ProposedConsensus final : public ConsensusStrategy {
 public:
  ProposedConsensus(CommGraph graph, CiOptions ci, PassiveOptions passive = {},
                    FusionOptions fusion = {});
  SharedStateMessage Outgoing(const Agent& sender, int partner, double t) const override;
  void Direct(Agent& agent, const SharedStateMessage& sent,
              const SharedStateMessage& received) const override;
  void Passive(Agent& agent, const std::vector<SharedStateMessage>& heard) const override;

  // The pair's consensus distribution of the shared state from the two
  // beliefs (either order): CI with the lower sender's weight w, then MLG
  // fusion. Public because tests and listeners need the very same answer.
  filters::Belief PairConsensus(const SharedStateMessage& a, const SharedStateMessage& b) const;

 private:
  // CI between `own` (weight w of `ci`) and `other` (1 - w), fusion, and
  // reconditioning of the agent's blocks outside `own`.
  void FuseInto(Agent& agent, const filters::Belief& own, const filters::Belief& other,
                const CiOptions& ci) const;

  CommGraph graph_;
  CiOptions ci_;
  PassiveOptions passive_;
  FusionOptions fusion_;
};

class SotaConsensus final : public ConsensusStrategy {
 public:
  // `weight`: the handset CI weight w of the receiver (the paper: 0.99).
  explicit SotaConsensus(double weight = 0.99);
  SharedStateMessage Outgoing(const Agent& sender, int partner, double t) const override;
  void Direct(Agent& agent, const SharedStateMessage& sent,
              const SharedStateMessage& received) const override;
  void Passive(Agent& agent, const std::vector<SharedStateMessage>& heard) const override;

 private:
  // P <- P / w, then the pseudomeasurement of each message's overlap with
  // the agent's state; if the filter refuses one, the belief is restored.
  void Update(Agent& agent, const std::vector<const SharedStateMessage*>& messages) const;
  double weight_;
};

// The robots of a message's blocks, ascending.
std::vector<int> RobotsOf(const SharedStateMessage& message);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_STRATEGY_H_
