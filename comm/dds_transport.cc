#include "comm/dds_transport.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>
#include <utility>

#include <unistd.h>

#include "consensus/messages.h"

namespace dclipse::comm {
namespace {

std::string UniqueSession() {
  static std::atomic<long> count{0};
  return "dclipse-" + std::to_string(getpid()) + "-" + std::to_string(count++);
}

}  // namespace

DdsTransport::DdsTransport(std::vector<int> robots, DdsOptions options)
    : options_(std::move(options)) {
  if (options_.session.empty()) options_.session = UniqueSession();
  std::sort(robots.begin(), robots.end());
  if (robots.empty() || robots.front() < 1 ||
      std::adjacent_find(robots.begin(), robots.end()) != robots.end()) {
    throw std::invalid_argument("DdsTransport: robot ids must be distinct and >= 1");
  }
  for (int robot : robots) nodes_.emplace(robot, std::make_unique<DdsNode>(robot, options_));
  // Every writer matched with every other node's reader before the first
  // send: a sample written before that would reach nobody.
  const auto deadline = std::chrono::steady_clock::now() + options_.delivery_timeout;
  const std::uint32_t others = static_cast<std::uint32_t>(nodes_.size() - 1);
  for (const auto& [robot, node] : nodes_) {
    for (DdsTopic topic : {DdsTopic::kRmi, DdsTopic::kConsensus}) {
      const std::uint32_t found = node->WaitForReaders(topic, others, deadline);
      if (found < others) {
        throw std::runtime_error("DdsTransport: robot " + std::to_string(robot) + "'s writer on " +
                                 TopicName(topic) + " found " + std::to_string(found) + " of " +
                                 std::to_string(others) + " readers within " +
                                 std::to_string(options_.delivery_timeout.count()) + " ms");
      }
    }
  }
}

DdsTransport::~DdsTransport() = default;

long DdsTransport::foreign() const {
  long foreign = 0;
  for (const auto& [robot, node] : nodes_) foreign += node->foreign();
  return foreign;
}

DdsNode& DdsTransport::NodeOf(int robot, const char* role) {
  const auto it = nodes_.find(robot);
  if (it == nodes_.end()) {
    throw std::invalid_argument(std::string("DdsTransport: the ") + role + " " +
                                std::to_string(robot) + " is not a node of this transport");
  }
  return *it->second;
}

template <class Message>
consensus::Delivery<Message> DdsTransport::Publish(
    DdsTopic topic, const Message& message, const std::vector<int>& receivers,
    Message (*decode)(const std::vector<std::uint8_t>&)) {
  const int sender = message.sender;
  DdsNode& from = NodeOf(sender, "sender");
  // A node does not take its own samples (ignore-local), nor one sample twice.
  for (size_t k = 0; k < receivers.size(); ++k) {
    NodeOf(receivers[k], "receiver");
    if (receivers[k] == sender || std::find(receivers.begin(), receivers.begin() + k,
                                            receivers[k]) != receivers.begin() + k) {
      throw std::invalid_argument("DdsTransport: receiver " + std::to_string(receivers[k]) +
                                  " is the sender or listed twice");
    }
  }
  const std::vector<std::uint8_t> payload = consensus::Serialize(message);
  const std::uint64_t number = from.Write(topic, payload, receivers);
  ++stats_.messages;
  stats_.bytes += static_cast<long>(payload.size());
  if (topic == DdsTopic::kConsensus) stats_.state_bytes += static_cast<long>(payload.size());

  // Every other node takes the sample (a node it is not for drops it), so
  // that no reader keeps what nobody awaits.
  const auto deadline = std::chrono::steady_clock::now() + options_.delivery_timeout;
  consensus::Delivery<Message> delivery;
  std::vector<std::uint8_t> first, got;
  for (int receiver : receivers) {
    if (nodes_.at(receiver)->Await(topic, sender, number, deadline, &got)) {
      if (delivery.receivers.empty()) first = std::move(got);
      delivery.receivers.push_back(receiver);
    } else {
      ++stats_.lost;
    }
  }
  for (auto& [robot, node] : nodes_) {
    if (robot == sender ||
        std::find(receivers.begin(), receivers.end(), robot) != receivers.end()) {
      continue;
    }
    node->Await(topic, sender, number, deadline, &got);
  }
  if (!delivery.receivers.empty()) delivery.message = decode(first);
  return delivery;
}

consensus::Delivery<consensus::RmiMessage> DdsTransport::Send(const consensus::RmiMessage& message,
                                                              std::vector<int> receivers) {
  return Publish(DdsTopic::kRmi, message, receivers, &consensus::DeserializeRmi);
}

consensus::Delivery<consensus::SharedStateMessage> DdsTransport::Send(
    const consensus::SharedStateMessage& message, std::vector<int> receivers) {
  return Publish(DdsTopic::kConsensus, message, receivers, &consensus::DeserializeSharedState);
}

}  // namespace dclipse::comm
