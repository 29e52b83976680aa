#include "comm/dds_transport.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <glog/logging.h>
#include <unistd.h>

#include "consensus/messages.h"
#include "dds/dds.h"
#include "wire_message.h"

namespace dclipse::comm {
namespace {

constexpr const char* kTopicNames[] = {"dclipse_rmi", "dclipse_consensus"};
constexpr int kTakeBatch = 16;

// Throws std::runtime_error naming the call if a DDS return code is an error.
dds_entity_t Check(dds_entity_t entity, const std::string& what) {
  if (entity < 0) {
    throw std::runtime_error("DdsTransport: " + what + " failed: " + dds_strretcode(entity));
  }
  return entity;
}

// Owns a QoS object.
struct Qos {
  Qos() : qos(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(qos); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* qos;
};

std::string UniqueSession() {
  static std::atomic<long> count{0};
  return "dclipse-" + std::to_string(getpid()) + "-" + std::to_string(count++);
}

}  // namespace

struct DdsTransport::Node {
  dds_entity_t participant = 0;
  dds_entity_t writer[2] = {0, 0};
  dds_entity_t reader[2] = {0, 0};
  dds_entity_t waitset[2] = {0, 0};
  std::uint64_t sent[2] = {0, 0};
};

DdsTransport::DdsTransport(std::vector<int> robots, DdsOptions options)
    : options_(std::move(options)) {
  if (options_.session.empty()) options_.session = UniqueSession();
  std::sort(robots.begin(), robots.end());
  if (robots.empty() || robots.front() < 1 ||
      std::adjacent_find(robots.begin(), robots.end()) != robots.end()) {
    throw std::invalid_argument("DdsTransport: robot ids must be distinct and >= 1");
  }
  Qos data;  // the topics', writers' and readers'
  dds_qset_reliability(data.qos, DDS_RELIABILITY_RELIABLE,
                       DDS_MSECS(options_.delivery_timeout.count()));
  dds_qset_history(data.qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_durability(data.qos, DDS_DURABILITY_VOLATILE);
  dds_qset_ignorelocal(data.qos, DDS_IGNORELOCAL_PARTICIPANT);
  Qos partition;  // the publishers' and subscribers'
  dds_qset_partition1(partition.qos, options_.session.c_str());
  for (int robot : robots) {
    auto node = std::make_unique<Node>();
    const std::string name = "robot " + std::to_string(robot) + "'s ";
    node->participant =
        Check(dds_create_participant(options_.domain_id, nullptr, nullptr), name + "participant");
    const dds_entity_t publisher =
        Check(dds_create_publisher(node->participant, partition.qos, nullptr), name + "publisher");
    const dds_entity_t subscriber = Check(
        dds_create_subscriber(node->participant, partition.qos, nullptr), name + "subscriber");
    for (int kind : {kRmi, kConsensus}) {
      const dds_entity_t topic =
          Check(dds_create_topic(node->participant, &dclipse_comm_WireMessage_desc,
                                 kTopicNames[kind], data.qos, nullptr),
                name + "topic " + kTopicNames[kind]);
      node->writer[kind] = Check(dds_create_writer(publisher, topic, data.qos, nullptr),
                                 name + "writer on " + kTopicNames[kind]);
      node->reader[kind] = Check(dds_create_reader(subscriber, topic, data.qos, nullptr),
                                 name + "reader on " + kTopicNames[kind]);
      node->waitset[kind] = Check(dds_create_waitset(node->participant), name + "waitset");
      const dds_entity_t readable = Check(
          dds_create_readcondition(node->reader[kind], DDS_ANY_STATE), name + "read condition");
      Check(dds_waitset_attach(node->waitset[kind], readable, 0), name + "waitset attach");
    }
    nodes_.emplace(robot, std::move(node));
  }
  // Every writer matched with every other node's reader before the first
  // send: a sample written before that would reach nobody.
  const auto deadline = std::chrono::steady_clock::now() + options_.delivery_timeout;
  const std::uint32_t others = static_cast<std::uint32_t>(nodes_.size() - 1);
  for (const auto& [robot, node] : nodes_) {
    for (int kind : {kRmi, kConsensus}) {
      dds_publication_matched_status_t status{};
      for (;;) {
        Check(dds_get_publication_matched_status(node->writer[kind], &status), "matched status");
        if (status.current_count >= others) break;
        if (std::chrono::steady_clock::now() > deadline) {
          throw std::runtime_error(
              "DdsTransport: robot " + std::to_string(robot) + "'s writer on " + kTopicNames[kind] +
              " found " + std::to_string(status.current_count) + " of " + std::to_string(others) +
              " readers within " + std::to_string(options_.delivery_timeout.count()) + " ms");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
  }
}

DdsTransport::~DdsTransport() {
  for (auto& [robot, node] : nodes_) dds_delete(node->participant);
}

DdsTransport::Node& DdsTransport::NodeOf(int robot, const char* role) {
  const auto it = nodes_.find(robot);
  if (it == nodes_.end()) {
    throw std::invalid_argument(std::string("DdsTransport: the ") + role + " " +
                                std::to_string(robot) + " is not a node of this transport");
  }
  return *it->second;
}

bool DdsTransport::Await(Node& node, Kind kind, int sender, std::uint64_t number,
                         std::chrono::steady_clock::time_point deadline,
                         std::vector<std::uint8_t>* bytes) {
  for (;;) {
    void* samples[kTakeBatch] = {nullptr};
    dds_sample_info_t infos[kTakeBatch];
    const dds_return_t taken =
        Check(dds_take(node.reader[kind], samples, infos, kTakeBatch, kTakeBatch), "take");
    bool found = false;
    for (dds_return_t k = 0; k < taken; ++k) {
      const auto* sample = static_cast<const dclipse_comm_WireMessage*>(samples[k]);
      if (infos[k].valid_data && sample->sender == sender && sample->number == number && !found) {
        bytes->assign(sample->bytes._buffer, sample->bytes._buffer + sample->bytes._length);
        found = true;
        continue;
      }
      ++foreign_;
      LOG_FIRST_N(WARNING, 20) << "DdsTransport: ignored a sample on " << kTopicNames[kind]
                               << (infos[k].valid_data
                                       ? " from robot " + std::to_string(sample->sender) +
                                             " numbered " + std::to_string(sample->number)
                                       : std::string(" without data"))
                               << " while waiting for robot " << sender << "'s " << number;
    }
    if (taken > 0) dds_return_loan(node.reader[kind], samples, taken);
    if (found) return true;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
    Check(dds_waitset_wait(node.waitset[kind], nullptr, 0, DDS_USECS(wait.count())), "wait");
  }
}

template <class Message>
consensus::Delivery<Message> DdsTransport::Publish(
    Kind kind, const Message& message, const std::vector<int>& receivers,
    Message (*decode)(const std::vector<std::uint8_t>&)) {
  const int sender = message.sender;
  Node& from = NodeOf(sender, "sender");
  // A node does not take its own samples (ignore-local), nor one sample twice.
  for (size_t k = 0; k < receivers.size(); ++k) {
    NodeOf(receivers[k], "receiver");
    if (receivers[k] == sender || std::find(receivers.begin(), receivers.begin() + k,
                                            receivers[k]) != receivers.begin() + k) {
      throw std::invalid_argument("DdsTransport: receiver " + std::to_string(receivers[k]) +
                                  " is the sender or listed twice");
    }
  }
  std::vector<std::int32_t> addressed(receivers.begin(), receivers.end());
  std::vector<std::uint8_t> payload = consensus::Serialize(message);
  dclipse_comm_WireMessage sample{};
  sample.sender = sender;
  sample.number = ++from.sent[kind];
  sample.receivers._buffer = addressed.data();
  sample.receivers._length = sample.receivers._maximum =
      static_cast<std::uint32_t>(addressed.size());
  sample.receivers._release = false;
  sample.bytes._buffer = payload.data();
  sample.bytes._length = sample.bytes._maximum = static_cast<std::uint32_t>(payload.size());
  sample.bytes._release = false;
  Check(dds_write(from.writer[kind], &sample), "write");
  ++stats_.messages;
  stats_.bytes += static_cast<long>(payload.size());
  if (kind == kConsensus) stats_.state_bytes += static_cast<long>(payload.size());

  // Every other node takes the sample (a node it is not for drops it), so
  // that no reader keeps what nobody awaits.
  const auto deadline = std::chrono::steady_clock::now() + options_.delivery_timeout;
  consensus::Delivery<Message> delivery;
  std::vector<std::uint8_t> first, got;
  for (int receiver : receivers) {
    if (Await(*nodes_.at(receiver), kind, sender, sample.number, deadline, &got)) {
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
    Await(*node, kind, sender, sample.number, deadline, &got);
  }
  if (!delivery.receivers.empty()) delivery.message = decode(first);
  return delivery;
}

consensus::Delivery<consensus::RmiMessage> DdsTransport::Send(const consensus::RmiMessage& message,
                                                              std::vector<int> receivers) {
  return Publish(kRmi, message, receivers, &consensus::DeserializeRmi);
}

consensus::Delivery<consensus::SharedStateMessage> DdsTransport::Send(
    const consensus::SharedStateMessage& message, std::vector<int> receivers) {
  return Publish(kConsensus, message, receivers, &consensus::DeserializeSharedState);
}

}  // namespace dclipse::comm
