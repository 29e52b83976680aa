// One DDS node: a robot's domain participant with, per message kind, a
// writer and a reader on the kind's topic ("dclipse_rmi",
// "dclipse_consensus", and "dclipse_clock", the lockstep coordinator's ticks
// and the robots' acknowledgements, comm/lockstep.h; sample type
// comm/wire_message.idl) in one session's partition, with the QoS that
// comm/dds_transport.h documents, and its operations: a sample written (the
// message's bytes, numbered per topic), a sample awaited, and every sample
// that has arrived taken. DdsTransport is a team of nodes in one process; a
// robot in a process of its own is one node (benchmarks/comm_roundtrip.cc
// times the round trip between two processes; experiments/robot_process.h
// runs a robot), and the lockstep coordinator is node 0.
//
// Contract: the constructor throws std::runtime_error naming the DDS call
// that failed and std::invalid_argument for an empty session; Write and
// Await throw std::runtime_error naming the call that failed.
#ifndef DCLIPSE_COMM_DDS_NODE_H_
#define DCLIPSE_COMM_DDS_NODE_H_

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace dclipse::comm {

struct DdsOptions {
  std::uint32_t domain_id = 0;
  // The partition of this transport's samples; empty: a name unique to this
  // process and transport (a DdsNode needs it set).
  std::string session;
  // How long a send waits for a sample to arrive at each node, and the
  // constructor for the nodes to discover each other.
  std::chrono::milliseconds delivery_timeout{2000};
};

enum class DdsTopic { kRmi = 0, kConsensus = 1, kClock = 2 };
constexpr int kNumTopics = 3;
const char* TopicName(DdsTopic topic);

// A sample as it was taken.
struct DdsSample {
  int sender = 0;
  std::uint64_t number = 0;
  std::vector<int> receivers;
  std::vector<std::uint8_t> bytes;
};

class DdsNode {
 public:
  DdsNode(int robot, const DdsOptions& options);
  ~DdsNode();
  DdsNode(const DdsNode&) = delete;
  DdsNode& operator=(const DdsNode&) = delete;

  int robot() const { return robot_; }

  // Publishes `bytes`, addressed to `receivers`, as this node's next sample
  // on the topic; returns its number (1 for the first on the topic).
  std::uint64_t Write(DdsTopic topic, const std::vector<std::uint8_t>& bytes,
                      const std::vector<int>& receivers);
  // Takes samples from the topic's reader until the one numbered `number`
  // from `sender` arrives (its bytes into `bytes`; true) or the deadline
  // passes (false). Every other sample taken (another sender's or number,
  // invalid data) is logged and counted in foreign(), and changes nothing.
  bool Await(DdsTopic topic, int sender, std::uint64_t number,
             std::chrono::steady_clock::time_point deadline, std::vector<std::uint8_t>* bytes);
  // Takes every sample with data that has arrived on the topic, waiting
  // until at least one has or the deadline passes; appends them to
  // `samples` in arrival order and returns how many. Samples without data
  // are counted in foreign().
  int TakeArrived(DdsTopic topic, std::chrono::steady_clock::time_point deadline,
                  std::vector<DdsSample>* samples);
  // The readers this node's writer on the topic has matched, once they are
  // at least `count` or the deadline has passed.
  std::uint32_t WaitForReaders(DdsTopic topic, std::uint32_t count,
                               std::chrono::steady_clock::time_point deadline);

  // The ids of the nodes whose readers this node's writer on the topic has
  // matched (each reader carries its node's id as its user data).
  std::vector<int> MatchedNodes(DdsTopic topic);
  // Waits until every matched reader has acknowledged what this node wrote
  // (so that a process that ends after its last write loses none of it), or
  // the timeout passes; returns whether they all did.
  bool WaitForAcknowledgements(std::chrono::milliseconds timeout);

  long foreign() const { return foreign_; }

 private:
  int robot_;
  // dds_entity_t handles (int32_t), so that Cyclone's headers stay out of
  // this one; per topic, indexed by DdsTopic.
  std::int32_t participant_ = 0;
  std::int32_t writer_[kNumTopics] = {0, 0, 0};
  std::int32_t reader_[kNumTopics] = {0, 0, 0};
  std::int32_t waitset_[kNumTopics] = {0, 0, 0};
  std::uint64_t sent_[kNumTopics] = {0, 0, 0};
  long foreign_ = 0;
};

}  // namespace dclipse::comm

#endif  // DCLIPSE_COMM_DDS_NODE_H_
