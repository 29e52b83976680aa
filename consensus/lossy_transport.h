// Message loss as a property of the link: LossyTransport wraps any transport
// (the in-process MessageBus, a network one) and loses each delivery, one
// message to one receiver, with a fixed probability per message kind (RMIs,
// consensus messages), independently of the others, as a radio link loses
// packets: a broadcast can reach the partner
// of an exchange and miss a listener, or the reverse. What a lost delivery
// does to the protocol is the protocol's rule (consensus/protocol.h): an
// agent that misses an RMI bridges the gap with a zero RMI, one that misses
// its partner's consensus message does not fuse it.
//
// The draws come from the generator the caller seeds (a study seeds one per
// trial, so that a run is reproducible and independent of the thread count):
// receiver k of a send, in the order given, is lost if u_k < p with u_k the
// generator's next 53 bits as a double in [0, 1).
#ifndef DCLIPSE_CONSENSUS_LOSSY_TRANSPORT_H_
#define DCLIPSE_CONSENSUS_LOSSY_TRANSPORT_H_

#include <memory>
#include <random>
#include <vector>

#include "consensus/transport.h"

namespace dclipse::consensus {

// The probability that one delivery is lost, per message kind, in [0, 1].
struct LossProbabilities {
  double rmi = 0.0;
  double consensus = 0.0;
};

class LossyTransport final : public Transport {
 public:
  // Throws std::invalid_argument unless `inner` is set and both
  // probabilities are in [0, 1].
  LossyTransport(std::unique_ptr<Transport> inner, LossProbabilities loss, std::mt19937_64 rng);

  Delivery<RmiMessage> Send(const RmiMessage& message, std::vector<int> receivers) override;
  Delivery<SharedStateMessage> Send(const SharedStateMessage& message,
                                    std::vector<int> receivers) override;
  // The inner transport's totals, and the deliveries this one lost.
  TransportStats stats() const override;

 private:
  // Removes the receivers whose delivery is lost, keeping the others' order.
  template <class Message>
  Delivery<Message> Lose(Delivery<Message> delivery, double probability);

  std::unique_ptr<Transport> inner_;
  LossProbabilities loss_;
  std::mt19937_64 rng_;
  long lost_ = 0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_LOSSY_TRANSPORT_H_
