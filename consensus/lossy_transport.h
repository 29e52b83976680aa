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
// A delay: the protocol is slotted (an RMI round, an exchange: every
// message of one instant), and a receiver waits for a message until a
// deadline after it was sent and no longer. With a delay model each delivery
// that is not lost takes an exponentially distributed extra delay of the
// model's mean; one that would come after the deadline is late, and lost
// like one lost at random (counted with them). The same model, with the same
// deadline, is what a robot in a process of its own applies to what reaches
// it (experiments/robot_process.h), where in real time it also waits for it.
//
// The draws come from the generator the caller seeds (a study seeds one per
// trial, so that a run is reproducible and independent of the thread count):
// receiver k of a send, in the order given, is lost if u_k < p with u_k
// Uniform53 of the generator; then, with a delay model, its delay is
// DrawDelay's next draw.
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

// The extra delay of one delivery: exponential with mean `mean_s` (0: none,
// and no draw); late, and lost, if it exceeds `deadline_s`.
struct DelayModel {
  double mean_s = 0.0;
  double deadline_s = 0.1;
};

// The generator's next 53 bits as a double in [0, 1).
double Uniform53(std::mt19937_64& rng);
// A delay of the model (0 without one, with no draw).
double DrawDelay(const DelayModel& delay, std::mt19937_64& rng);
// Throws std::invalid_argument unless the probabilities are in [0, 1], the
// mean delay >= 0 and the deadline > 0, all finite.
void CheckLinkFaults(const LossProbabilities& loss, const DelayModel& delay);

class LossyTransport final : public Transport {
 public:
  // Throws std::invalid_argument unless `inner` is set and CheckLinkFaults
  // accepts the loss and delay.
  LossyTransport(std::unique_ptr<Transport> inner, LossProbabilities loss, std::mt19937_64 rng,
                 DelayModel delay = {});

  Delivery<RmiMessage> Send(const RmiMessage& message, std::vector<int> receivers) override;
  Delivery<SharedStateMessage> Send(const SharedStateMessage& message,
                                    std::vector<int> receivers) override;
  // The inner transport's totals, and the deliveries this one lost.
  TransportStats stats() const override;

 private:
  // Removes the receivers whose delivery is lost or late, keeping the
  // others' order.
  template <class Message>
  Delivery<Message> Lose(Delivery<Message> delivery, double probability);

  std::unique_ptr<Transport> inner_;
  LossProbabilities loss_;
  DelayModel delay_;
  std::mt19937_64 rng_;
  long lost_ = 0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_LOSSY_TRANSPORT_H_
