#include "comm/dds_node.h"

#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <glog/logging.h>

#include "dds/dds.h"
#include "wire_message.h"

namespace dclipse::comm {
namespace {

constexpr const char* kTopicNames[] = {"dclipse_rmi", "dclipse_consensus", "dclipse_clock"};
constexpr int kTakeBatch = 16;
constexpr DdsTopic kTopics[] = {DdsTopic::kRmi, DdsTopic::kConsensus, DdsTopic::kClock};

int Index(DdsTopic topic) { return static_cast<int>(topic); }

// Throws std::runtime_error naming the call if a DDS return code is an error.
dds_entity_t Check(dds_entity_t entity, const std::string& what) {
  if (entity < 0) {
    throw std::runtime_error("DDS node: " + what + " failed: " + dds_strretcode(entity));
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

}  // namespace

const char* TopicName(DdsTopic topic) { return kTopicNames[Index(topic)]; }

DdsNode::DdsNode(int robot, const DdsOptions& options) : robot_(robot) {
  if (options.session.empty()) throw std::invalid_argument("DdsNode: the session is empty");
  Qos data;  // the topics', writers' and readers'
  dds_qset_reliability(data.qos, DDS_RELIABILITY_RELIABLE,
                       DDS_MSECS(options.delivery_timeout.count()));
  dds_qset_history(data.qos, DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_durability(data.qos, DDS_DURABILITY_VOLATILE);
  dds_qset_ignorelocal(data.qos, DDS_IGNORELOCAL_PARTICIPANT);
  Qos partition;  // the publishers' and subscribers'
  dds_qset_partition1(partition.qos, options.session.c_str());
  const std::string name = "robot " + std::to_string(robot) + "'s ";
  participant_ =
      Check(dds_create_participant(options.domain_id, nullptr, nullptr), name + "participant");
  const dds_entity_t publisher =
      Check(dds_create_publisher(participant_, partition.qos, nullptr), name + "publisher");
  const dds_entity_t subscriber =
      Check(dds_create_subscriber(participant_, partition.qos, nullptr), name + "subscriber");
  // The readers carry the node's id as their user data, so that a writer
  // knows which nodes it has matched (MatchedNodes).
  Qos reading;
  dds_copy_qos(reading.qos, data.qos);
  const std::int32_t id = robot;
  dds_qset_userdata(reading.qos, &id, sizeof id);
  for (DdsTopic topic : kTopics) {
    const int k = Index(topic);
    const dds_entity_t entity = Check(dds_create_topic(participant_, &dclipse_comm_WireMessage_desc,
                                                       kTopicNames[k], data.qos, nullptr),
                                      name + "topic " + kTopicNames[k]);
    writer_[k] = Check(dds_create_writer(publisher, entity, data.qos, nullptr),
                       name + "writer on " + kTopicNames[k]);
    reader_[k] = Check(dds_create_reader(subscriber, entity, reading.qos, nullptr),
                       name + "reader on " + kTopicNames[k]);
    waitset_[k] = Check(dds_create_waitset(participant_), name + "waitset");
    const dds_entity_t readable =
        Check(dds_create_readcondition(reader_[k], DDS_ANY_STATE), name + "read condition");
    Check(dds_waitset_attach(waitset_[k], readable, 0), name + "waitset attach");
  }
}

DdsNode::~DdsNode() { dds_delete(participant_); }

std::uint64_t DdsNode::Write(DdsTopic topic, const std::vector<std::uint8_t>& bytes,
                             const std::vector<int>& receivers) {
  const int k = Index(topic);
  std::vector<std::int32_t> addressed(receivers.begin(), receivers.end());
  dclipse_comm_WireMessage sample{};
  sample.sender = robot_;
  sample.number = ++sent_[k];
  sample.receivers._buffer = addressed.data();
  sample.receivers._length = sample.receivers._maximum =
      static_cast<std::uint32_t>(addressed.size());
  sample.receivers._release = false;
  // dds_write only reads the sample.
  sample.bytes._buffer = const_cast<std::uint8_t*>(bytes.data());
  sample.bytes._length = sample.bytes._maximum = static_cast<std::uint32_t>(bytes.size());
  sample.bytes._release = false;
  Check(dds_write(writer_[k], &sample), "write");
  return sample.number;
}

bool DdsNode::Await(DdsTopic topic, int sender, std::uint64_t number,
                    std::chrono::steady_clock::time_point deadline,
                    std::vector<std::uint8_t>* bytes) {
  for (;;) {
    std::vector<DdsSample> samples;
    const int taken = TakeArrived(topic, deadline, &samples);
    bool found = false;
    for (DdsSample& sample : samples) {
      if (!found && sample.sender == sender && sample.number == number) {
        *bytes = std::move(sample.bytes);
        found = true;
        continue;
      }
      ++foreign_;
      LOG_FIRST_N(WARNING, 20) << "DDS node " << robot_ << ": ignored a sample on "
                               << kTopicNames[Index(topic)] << " from robot " << sample.sender
                               << " numbered " << sample.number << " while waiting for robot "
                               << sender << "'s " << number;
    }
    if (found) return true;
    if (taken == 0) return false;  // the deadline passed
  }
}

int DdsNode::TakeArrived(DdsTopic topic, std::chrono::steady_clock::time_point deadline,
                         std::vector<DdsSample>* samples) {
  const int k = Index(topic);
  for (;;) {
    void* loaned[kTakeBatch] = {nullptr};
    dds_sample_info_t infos[kTakeBatch];
    const dds_return_t taken =
        Check(dds_take(reader_[k], loaned, infos, kTakeBatch, kTakeBatch), "take");
    int kept = 0;
    for (dds_return_t s = 0; s < taken; ++s) {
      if (!infos[s].valid_data) {
        ++foreign_;
        continue;
      }
      const auto* sample = static_cast<const dclipse_comm_WireMessage*>(loaned[s]);
      DdsSample& out = samples->emplace_back();
      out.sender = sample->sender;
      out.number = sample->number;
      out.receivers.assign(sample->receivers._buffer,
                           sample->receivers._buffer + sample->receivers._length);
      out.bytes.assign(sample->bytes._buffer, sample->bytes._buffer + sample->bytes._length);
      ++kept;
    }
    if (taken > 0) dds_return_loan(reader_[k], loaned, taken);
    if (kept > 0) return kept;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return 0;
    const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
    Check(dds_waitset_wait(waitset_[k], nullptr, 0, DDS_USECS(wait.count())), "wait");
  }
}

bool DdsNode::WaitForAcknowledgements(std::chrono::milliseconds timeout) {
  bool all = true;
  for (DdsTopic topic : kTopics) {
    all &= dds_wait_for_acks(writer_[Index(topic)], DDS_MSECS(timeout.count())) == DDS_RETCODE_OK;
  }
  return all;
}

std::vector<int> DdsNode::MatchedNodes(DdsTopic topic) {
  const dds_entity_t writer = writer_[Index(topic)];
  std::vector<dds_instance_handle_t> handles(64);
  for (;;) {
    const dds_return_t count = Check(
        dds_get_matched_subscriptions(writer, handles.data(), handles.size()), "matched readers");
    if (static_cast<size_t>(count) <= handles.size()) {
      handles.resize(static_cast<size_t>(count));
      break;
    }
    handles.resize(static_cast<size_t>(count));
  }
  std::vector<int> nodes;
  for (dds_instance_handle_t handle : handles) {
    dds_builtintopic_endpoint_t* reader = dds_get_matched_subscription_data(writer, handle);
    if (reader == nullptr) continue;  // gone since
    void* data = nullptr;
    size_t size = 0;
    if (dds_qget_userdata(reader->qos, &data, &size) && size == sizeof(std::int32_t)) {
      std::int32_t id = 0;
      std::memcpy(&id, data, sizeof id);
      nodes.push_back(id);
    }
    dds_free(data);
    dds_builtintopic_free_endpoint(reader);  // the struct too
  }
  return nodes;
}

std::uint32_t DdsNode::WaitForReaders(DdsTopic topic, std::uint32_t count,
                                      std::chrono::steady_clock::time_point deadline) {
  dds_publication_matched_status_t status{};
  for (;;) {
    Check(dds_get_publication_matched_status(writer_[Index(topic)], &status), "matched status");
    if (status.current_count >= count || std::chrono::steady_clock::now() > deadline) {
      return status.current_count;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace dclipse::comm
