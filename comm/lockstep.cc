#include "comm/lockstep.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include <glog/logging.h>

#include "consensus/wire.h"

namespace dclipse::comm {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::uint8_t kTickKind = 1;
constexpr std::uint8_t kAckKind = 2;

std::vector<std::uint8_t> Encode(std::uint8_t kind, const SyncPoint& point) {
  consensus::wire::ByteWriter out(1 + 8 + consensus::wire::kDoubleBytes);
  out.U8(kind);
  out.I64(point.sequence);
  out.F64(point.time);
  return out.Take();
}

SyncPoint Decode(std::uint8_t kind, const std::vector<std::uint8_t>& bytes, const char* function) {
  consensus::wire::ByteReader in(bytes, function);
  const std::uint8_t found = in.U8("kind");
  if (found != kind) {
    in.Fail("kind " + std::to_string(found) + " where " + std::to_string(kind) + " was expected");
  }
  SyncPoint point;
  point.sequence = in.I64("sequence");
  point.time = in.F64("time");
  in.ExpectEnd();
  return point;
}

}  // namespace

std::vector<std::uint8_t> EncodeTick(const SyncPoint& tick) { return Encode(kTickKind, tick); }
SyncPoint DecodeTick(const std::vector<std::uint8_t>& bytes) {
  return Decode(kTickKind, bytes, "DecodeTick");
}
std::vector<std::uint8_t> EncodeAck(const SyncPoint& next) { return Encode(kAckKind, next); }
SyncPoint DecodeAck(const std::vector<std::uint8_t>& bytes) {
  return Decode(kAckKind, bytes, "DecodeAck");
}

Mailbox::Mailbox(DdsNode& node, std::chrono::milliseconds timeout, int num_robots,
                 std::function<bool(DdsTopic, int)> wanted)
    : node_(node), timeout_(timeout), num_robots_(num_robots), wanted_(std::move(wanted)) {}

DdsSample Mailbox::Await(DdsTopic topic, int sender, std::uint64_t number) {
  std::optional<DdsSample> sample = AwaitUntil(topic, sender, number, Clock::now() + timeout_);
  if (!sample) {
    throw std::runtime_error("node " + std::to_string(node_.robot()) + ": sample " +
                             std::to_string(number) + " of node " + std::to_string(sender) +
                             " on " + TopicName(topic) + " did not arrive within " +
                             std::to_string(timeout_.count()) + " ms");
  }
  return std::move(*sample);
}

std::optional<DdsSample> Mailbox::AwaitUntil(DdsTopic topic, int sender, std::uint64_t number,
                                             Clock::time_point deadline) {
  const auto key = std::make_tuple(static_cast<int>(topic), sender, number);
  for (bool last = false;; last = Clock::now() >= deadline) {
    const auto it = pending_.find(key);
    if (it != pending_.end()) {
      DdsSample sample = std::move(it->second);
      pending_.erase(it);
      return sample;
    }
    if (last) return std::nullopt;
    Take(topic, deadline);
  }
}

void Mailbox::Take(DdsTopic topic, Clock::time_point deadline) {
  std::vector<DdsSample> arrived;
  node_.TakeArrived(topic, deadline, &arrived);
  for (DdsSample& sample : arrived) {
    const auto at = std::make_tuple(static_cast<int>(topic), sample.sender, sample.number);
    const char* reason = nullptr;
    if (sample.sender < 0 || sample.sender > num_robots_) {
      reason = "a foreign sender, not of this team";
      ++foreign_;
    } else if (!wanted_(topic, sample.sender)) {
      ++dropped_;  // another robot's acknowledgement: nothing to report
      continue;
    } else if (!pending_.emplace(at, std::move(sample)).second) {
      reason = "a second sample under its sender and number";
      ++dropped_;
    }
    if (reason == nullptr) continue;
    LOG_FIRST_N(WARNING, 20) << "node " << node_.robot() << ": dropped sample " << std::get<2>(at)
                             << " of node " << std::get<1>(at) << " on " << TopicName(topic) << ": "
                             << reason;
  }
}

void Mailbox::DropLate(DdsTopic topic, int sender, std::uint64_t number) {
  auto it = pending_.lower_bound(std::make_tuple(static_cast<int>(topic), sender, 0));
  while (it != pending_.end() && std::get<0>(it->first) == static_cast<int>(topic) &&
         std::get<1>(it->first) == sender && std::get<2>(it->first) < number) {
    ++late_;
    LOG_FIRST_N(WARNING, 20) << "node " << node_.robot() << ": sample " << std::get<2>(it->first)
                             << " of node " << sender << " on " << TopicName(topic)
                             << " came after its deadline: dropped";
    it = pending_.erase(it);
  }
}

void Mailbox::Drain(DdsTopic topic) {
  std::vector<DdsSample> arrived;
  node_.TakeArrived(topic, Clock::now(), &arrived);
  dropped_ += static_cast<long>(arrived.size());
}

void WaitForNodes(DdsNode& node, const std::vector<int>& others,
                  std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (DdsTopic topic : {DdsTopic::kRmi, DdsTopic::kConsensus, DdsTopic::kClock}) {
    for (;;) {
      const std::vector<int> matched = node.MatchedNodes(topic);
      std::string missing;
      for (int other : others) {
        if (std::find(matched.begin(), matched.end(), other) == matched.end()) {
          missing += " " + std::to_string(other);
        }
      }
      if (missing.empty()) break;
      if (Clock::now() > deadline) {
        throw std::runtime_error("node " + std::to_string(node.robot()) + "'s writer on " +
                                 TopicName(topic) + " did not find the readers of nodes" + missing +
                                 " within " + std::to_string(timeout.count()) + " ms");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
}

std::vector<int> OtherNodes(int self, int num_robots, bool with_coordinator) {
  std::vector<int> others;
  for (int id = with_coordinator ? kCoordinator : 1; id <= num_robots; ++id) {
    if (id != self) others.push_back(id);
  }
  return others;
}

long RunCoordinator(const CoordinatorOptions& options) {
  if (options.num_robots < 1) throw std::invalid_argument("RunCoordinator: no robots");
  DdsNode node(kCoordinator, options.dds);
  WaitForNodes(node, OtherNodes(kCoordinator, options.num_robots, true), options.start_timeout);
  Mailbox mailbox(node, options.start_timeout, options.num_robots, [](DdsTopic topic, int sender) {
    return topic == DdsTopic::kClock && sender > 0;
  });
  long ticks = 0;
  auto last_report = Clock::now();
  for (;;) {
    // Every robot's acknowledgement of the last tick: the earliest point next.
    SyncPoint next;
    for (int robot = 1; robot <= options.num_robots; ++robot) {
      const DdsSample sample =
          mailbox.Await(DdsTopic::kClock, robot, static_cast<std::uint64_t>(ticks) + 1);
      const SyncPoint named = DecodeAck(sample.bytes);
      if (!named.none() && (next.none() || named.sequence < next.sequence)) next = named;
    }
    mailbox.set_timeout(options.timeout);
    mailbox.Drain(DdsTopic::kRmi);
    mailbox.Drain(DdsTopic::kConsensus);
    if (options.progress != nullptr && Clock::now() - last_report > std::chrono::seconds(1)) {
      last_report = Clock::now();
      *options.progress << "coordinator: tick " << ticks << ", t = " << next.time << " s"
                        << std::endl;
    }
    node.Write(DdsTopic::kClock, EncodeTick(next), {});
    ++ticks;
    if (next.none()) break;
  }
  // The finish's acknowledgements: every robot has written its estimates.
  for (int robot = 1; robot <= options.num_robots; ++robot) {
    mailbox.Await(DdsTopic::kClock, robot, static_cast<std::uint64_t>(ticks) + 1);
  }
  return ticks;
}

}  // namespace dclipse::comm
