// How the robots' messages travel (ARCHITECTURE.md, "Data flow"): a
// transport takes a message a robot sends to some receivers and hands back
// what they get and which of them got it. Who a message is for is the
// protocol's rule (consensus/protocol.h: every robot that holds the RMI's
// sender; the partner and every listener holding part of a consensus
// message), not the transport's; whether it arrives is the transport's.
//
// MessageBus (consensus/bus.h) is the in-process implementation: it
// serializes every message once and delivers the decoded copy to every
// receiver, counting messages and bytes. LossyTransport
// (consensus/lossy_transport.h) loses deliveries of any transport at random.
// A network transport implements the same interface.
#ifndef DCLIPSE_CONSENSUS_TRANSPORT_H_
#define DCLIPSE_CONSENSUS_TRANSPORT_H_

#include <vector>

#include "consensus/messages.h"

namespace dclipse::consensus {

// Totals of what was sent.
struct TransportStats {
  long messages = 0;
  long bytes = 0;
  long state_bytes = 0;  // of which consensus (shared-state) messages
  long lost = 0;         // deliveries lost: one per message and receiver
};

// What one send reached: the copy the receivers get and the receivers that
// got it, a subsequence of those it was sent to.
template <class Message>
struct Delivery {
  Message message;
  std::vector<int> receivers;
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends a message to the given robots. Throws std::invalid_argument if it
  // cannot be delivered to anyone (a codec that cannot decode it).
  virtual Delivery<RmiMessage> Send(const RmiMessage& message, std::vector<int> receivers) = 0;
  virtual Delivery<SharedStateMessage> Send(const SharedStateMessage& message,
                                            std::vector<int> receivers) = 0;
  virtual TransportStats stats() const = 0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_TRANSPORT_H_
