// The in-process transport of the distributed estimators: every message is
// serialized once (consensus/messages.h), counted with its size, and what
// every receiver gets is the decoded copy, so that the wire format is on the
// path of every exchange. It loses nothing.
#ifndef DCLIPSE_CONSENSUS_BUS_H_
#define DCLIPSE_CONSENSUS_BUS_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "consensus/messages.h"
#include "consensus/transport.h"

namespace dclipse::consensus {

class MessageBus final : public Transport {
 public:
  Delivery<RmiMessage> Send(const RmiMessage& message, std::vector<int> receivers) override {
    return {DeserializeRmi(Count(Serialize(message))), std::move(receivers)};
  }
  Delivery<SharedStateMessage> Send(const SharedStateMessage& message,
                                    std::vector<int> receivers) override {
    const std::vector<std::uint8_t> bytes = Count(Serialize(message));
    stats_.state_bytes += static_cast<long>(bytes.size());
    return {DeserializeSharedState(bytes), std::move(receivers)};
  }
  TransportStats stats() const override { return stats_; }

 private:
  std::vector<std::uint8_t> Count(std::vector<std::uint8_t> bytes) {
    ++stats_.messages;
    stats_.bytes += static_cast<long>(bytes.size());
    return bytes;
  }

  TransportStats stats_;
};

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_BUS_H_
