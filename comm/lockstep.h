// Lockstep replay over DDS (issue 15): robots that each run in a process of
// their own (experiments/robot_process.h) replay a recorded trial in step
// with a coordinator, so that a run is deterministic and gives the
// in-process simulation's estimates.
//
// The coordinator is DDS node 0 in the robots' session; it knows nothing of
// the trial. On the clock topic ("dclipse_clock") it publishes ticks and the
// robots acknowledge each one:
//   - at its start every robot acknowledges tick 0 (its clock sample 1);
//   - an acknowledgement names the robot's next synchronization point: the
//     trial sequence number and time of its next event at which the team
//     must talk (a scheduled exchange slot, or an inter-robot measurement at
//     an instant with no RMI round yet: consensus::RobotProtocol's rules), or
//     none;
//   - tick n (the coordinator's clock sample n) is the earliest of the
//     points the robots named after tick n - 1 (sequence, time), or the
//     finish when none named one; every robot processes its own events
//     before that sequence number, then holds the RMI round and the exchange
//     the point calls for, and acknowledges (its clock sample n + 1);
//   - after the finish's acknowledgements every process ends.
// Every other sample a node takes is numbered per sender and topic; a
// robot knows from the ticks how many every sender has written, so it awaits
// exactly (sender, number) and keeps samples that arrive early (Mailbox).
//
// Contract: a clock message that does not decode (wrong kind, truncated,
// trailing bytes) throws std::invalid_argument naming the field;
// Mailbox::Await and RunCoordinator throw std::runtime_error naming what they
// waited for when it does not arrive within the timeout (a robot that
// stopped), so that no process waits forever.
#ifndef DCLIPSE_COMM_LOCKSTEP_H_
#define DCLIPSE_COMM_LOCKSTEP_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <tuple>
#include <vector>

#include "comm/dds_node.h"

namespace dclipse::comm {

// The coordinator's node id on every topic.
constexpr int kCoordinator = 0;

// A synchronization point: a trial sequence number and its event's time.
struct SyncPoint {
  std::int64_t sequence = -1;  // -1: none (an acknowledgement), the finish (a tick)
  double time = 0.0;
  bool none() const { return sequence < 0; }
};

std::vector<std::uint8_t> EncodeTick(const SyncPoint& tick);
SyncPoint DecodeTick(const std::vector<std::uint8_t>& bytes);
std::vector<std::uint8_t> EncodeAck(const SyncPoint& next);
SyncPoint DecodeAck(const std::vector<std::uint8_t>& bytes);

// The samples a node awaits by (topic, sender, number), whatever order they
// arrive in. A sample from a node outside the team (not 0..num_robots: a
// foreign publisher) is dropped, counted in foreign() and logged; so is, in
// dropped(), one that `wanted` refuses (e.g. the other robots'
// acknowledgements a robot overhears) and a second sample under one key (a
// node that claims another's id); and, in late(), one that DropLate finds
// (real time, comm/real_time.h).
class Mailbox {
 public:
  Mailbox(DdsNode& node, std::chrono::milliseconds timeout, int num_robots,
          std::function<bool(DdsTopic, int sender)> wanted);
  // Waits for the sample for at most the timeout; throws if it does not come.
  DdsSample Await(DdsTopic topic, int sender, std::uint64_t number);
  // Waits for the sample until `deadline`; nullopt if it has not come (and
  // takes what has arrived even if the deadline has passed).
  std::optional<DdsSample> AwaitUntil(DdsTopic topic, int sender, std::uint64_t number,
                                      std::chrono::steady_clock::time_point deadline);
  // Drops the samples of (topic, sender) numbered below `number` that have
  // come: they came after their deadline.
  void DropLate(DdsTopic topic, int sender, std::uint64_t number);
  // Takes and drops what has arrived on a topic the node never awaits.
  void Drain(DdsTopic topic);
  long foreign() const { return foreign_; }
  long dropped() const { return dropped_; }
  long late() const { return late_; }
  void set_timeout(std::chrono::milliseconds timeout) { timeout_ = timeout; }

 private:
  void Take(DdsTopic topic, std::chrono::steady_clock::time_point deadline);

  DdsNode& node_;
  std::chrono::milliseconds timeout_;
  int num_robots_;
  std::function<bool(DdsTopic, int)> wanted_;
  std::map<std::tuple<int, int, std::uint64_t>, DdsSample> pending_;
  long foreign_ = 0;
  long dropped_ = 0;
  long late_ = 0;
};

// Waits until the node's writer on every topic has matched the readers of
// the nodes `others` (the other nodes of the run, whatever other node shares
// the session), so that nothing it writes reaches nobody; throws
// std::runtime_error naming the topic and the nodes missing otherwise.
void WaitForNodes(DdsNode& node, const std::vector<int>& others, std::chrono::milliseconds timeout);

// The nodes of a run of `num_robots` other than `self`: the robots 1..N and,
// in lockstep, the coordinator.
std::vector<int> OtherNodes(int self, int num_robots, bool with_coordinator);

struct CoordinatorOptions {
  int num_robots = 0;
  DdsOptions dds;  // its session must be the robots'
  // How long it waits for every robot to start and acknowledge tick 0, and
  // for each later acknowledgement.
  std::chrono::milliseconds start_timeout{60000};
  std::chrono::milliseconds timeout{30000};
  std::ostream* progress = nullptr;  // a line about once a second
};

// Runs the coordinator to the finish; returns the ticks published.
long RunCoordinator(const CoordinatorOptions& options);

}  // namespace dclipse::comm

#endif  // DCLIPSE_COMM_LOCKSTEP_H_
