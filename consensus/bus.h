// The broadcast medium of a distributed estimator: every message is
// serialized once (consensus/messages.h), counted with its size, and what
// the receivers get is the decoded copy, so that the wire format is on the
// path of every exchange. Who receives a message is the caller's rule (the
// partner and every listener holding part of it, ARCHITECTURE.md step 4).
#ifndef DCLIPSE_CONSENSUS_BUS_H_
#define DCLIPSE_CONSENSUS_BUS_H_

#include <cstdint>
#include <vector>

#include "consensus/messages.h"

namespace dclipse::consensus {

class MessageBus {
 public:
  RmiMessage Broadcast(const RmiMessage& message) {
    return DeserializeRmi(Count(Serialize(message)));
  }
  SharedStateMessage Broadcast(const SharedStateMessage& message) {
    const std::vector<std::uint8_t> bytes = Count(Serialize(message));
    state_bytes_ += static_cast<long>(bytes.size());
    return DeserializeSharedState(bytes);
  }

  long messages() const { return messages_; }
  long bytes() const { return bytes_; }
  // Of which consensus (shared-state) messages.
  long state_bytes() const { return state_bytes_; }

 private:
  std::vector<std::uint8_t> Count(std::vector<std::uint8_t> bytes) {
    ++messages_;
    bytes_ += static_cast<long>(bytes.size());
    return bytes;
  }

  long messages_ = 0;
  long bytes_ = 0;
  long state_bytes_ = 0;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_BUS_H_
