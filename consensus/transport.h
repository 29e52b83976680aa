// How the robots' messages travel (ARCHITECTURE.md, "Data flow"): a
// transport takes a message a robot sends and hands back what the receivers
// get. Who receives it is the protocol's rule (consensus/protocol.h: every
// robot that holds the RMI's sender; the partner and every listener holding
// part of a consensus message), not the transport's.
//
// MessageBus (consensus/bus.h) is the in-process implementation: it
// serializes every message once and delivers the decoded copy, counting
// messages and bytes. A network transport implements the same interface.
#ifndef DCLIPSE_CONSENSUS_TRANSPORT_H_
#define DCLIPSE_CONSENSUS_TRANSPORT_H_

#include "consensus/messages.h"

namespace dclipse::consensus {

// Totals of what was sent.
struct TransportStats {
  long messages = 0;
  long bytes = 0;
  long state_bytes = 0;  // of which consensus (shared-state) messages
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends a message; returns the copy every receiver gets. Throws
  // std::invalid_argument if the message cannot be delivered (a codec that
  // cannot decode it).
  virtual RmiMessage Send(const RmiMessage& message) = 0;
  virtual SharedStateMessage Send(const SharedStateMessage& message) = 0;
  virtual TransportStats stats() const = 0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_TRANSPORT_H_
