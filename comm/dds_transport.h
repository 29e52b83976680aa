// consensus::Transport over Eclipse Cyclone DDS, the middleware under ROS 2.
//
// Every robot of this process is a node (comm/dds_node.h): a domain
// participant with, per message kind, a writer and a reader on the kind's
// topic ("dclipse_rmi", "dclipse_consensus"; sample type
// comm/wire_message.idl). A send publishes
// the message's wire bytes (consensus/messages.h) from the sender's node,
// and every other node takes the sample from its reader; the receivers
// among them decode it with the in-process bus's codecs. Send returns when
// every other node has taken its sample or the delivery timeout has passed;
// a receiver whose sample did not arrive in time is a lost delivery
// (TransportStats::lost). With every robot in one process a run is therefore
// deterministic and gives the in-process bus's results bit for bit.
//
// QoS, both topics:
//   - RELIABLE: a sample is resent until its readers acknowledge it (an RMI
//     lost for good costs consistency, README "Lost messages"); a writer
//     blocks at most the delivery timeout for room in its history;
//   - KEEP_ALL history: nothing is overwritten before it is taken;
//   - VOLATILE durability: a late joiner gets nothing sent before it joined
//     (RMIs and consensus messages are about the present);
//   - ignore-local per participant: a node does not take its own samples;
//   - one partition per transport (its session name), so that transports
//     sharing a domain (parallel trials, other processes' studies) never
//     see each other's samples.
// A sample that is not the awaited one (another sender, another number,
// invalid data) is taken, logged and counted in foreign(), and changes
// nothing.
//
// The configuration comes from Cyclone's CYCLONEDDS_URI; comm/loopback.xml
// keeps every participant on 127.0.0.1 (what the tests use).
#ifndef DCLIPSE_COMM_DDS_TRANSPORT_H_
#define DCLIPSE_COMM_DDS_TRANSPORT_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "comm/dds_node.h"
#include "consensus/transport.h"

namespace dclipse::comm {

class DdsTransport final : public consensus::Transport {
 public:
  // One node per robot id (distinct, >= 1). Throws std::runtime_error naming
  // the DDS call that failed (no participant, no topic) or the nodes that did
  // not discover each other within the delivery timeout, and
  // std::invalid_argument for bad ids.
  explicit DdsTransport(std::vector<int> robots, DdsOptions options = {});
  ~DdsTransport() override;
  DdsTransport(const DdsTransport&) = delete;
  DdsTransport& operator=(const DdsTransport&) = delete;

  // The sender and every receiver must be nodes of this transport, the
  // receivers distinct and not the sender (std::invalid_argument otherwise). Throws
  // std::invalid_argument if the received bytes do not decode, as the bus does.
  consensus::Delivery<consensus::RmiMessage> Send(const consensus::RmiMessage& message,
                                                  std::vector<int> receivers) override;
  consensus::Delivery<consensus::SharedStateMessage> Send(
      const consensus::SharedStateMessage& message, std::vector<int> receivers) override;
  consensus::TransportStats stats() const override { return stats_; }

  // Samples taken that were not the awaited one.
  long foreign() const;
  const std::string& session() const { return options_.session; }

 private:
  // Serializes `message`, publishes it from its sender's node on the kind's
  // topic and returns the receivers that took it in time, in their order,
  // with the copy they got (`decode` of the bytes the first one took).
  template <class Message>
  consensus::Delivery<Message> Publish(DdsTopic topic, const Message& message,
                                       const std::vector<int>& receivers,
                                       Message (*decode)(const std::vector<std::uint8_t>&));
  DdsNode& NodeOf(int robot, const char* role);

  DdsOptions options_;
  std::map<int, std::unique_ptr<DdsNode>> nodes_;
  consensus::TransportStats stats_;
};

}  // namespace dclipse::comm

#endif  // DCLIPSE_COMM_DDS_TRANSPORT_H_
