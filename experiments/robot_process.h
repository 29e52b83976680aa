// One robot in a process of its own (issue 15's `dclipse_robot`, lockstep
// mode): it reads its stream (experiments/robot_stream.h), runs the same
// agent, strategy and per-robot protocol rules as the in-process
// simulation (consensus::RobotProtocol, built as DistributedEstimator::Run
// builds them), talks to the other robots over Cyclone DDS (comm/dds_node.h)
// and steps with the lockstep coordinator (comm/lockstep.h):
//
//   on tick (s, t)  it processes its own events with sequence numbers below
//                   s, evaluating before each as Replay does; then, if an RMI
//                   round is due at t, it writes its RMI sample (empty if it
//                   has no RMI: every robot writes one per round, so that
//                   sample numbers are the round's) and applies the RMIs
//                   addressed to it in sender order; if s is an exchange
//                   slot, the partners write their messages (addressed to the
//                   partner and the listeners), every robot awaits both and
//                   concludes the exchange with those addressed to it; then it
//                   acknowledges with its next synchronization point;
//   on the finish   it processes the rest of its events and evaluations.
//
// So every agent sees the operations of the in-process run in the same order
// with the same message bits: its estimates equal the simulation's to the
// bit (robot_process_test). Differences by design: a message that does not
// decode is dropped by the robots that could not decode it only (the team's
// Protocol drops the exchange for everyone), and messages are not lost at
// random (the loss flags are an error here).
//
// The estimates file: text, one record a line, doubles as the shortest
// decimal that reads back to the same bits:
//   dclipse.robot_estimates.v1
//   observer <id>
//   times <count> <t..>
//   sent <messages> <bytes> <consensus_bytes> <exchanges>
//                                (what this robot sent: its RMIs and consensus
//                                 messages, their sizes, and the exchanges it was
//                                 a partner of; the team's totals are the sums,
//                                 exchanges counted by both partners)
//   estimate <target> <k> <group> <ambient_size> <values..> <dim> <covariance row-major>
//                                (every target of the observer's full state,
//                                 ascending, each at k = 0..count-1)
//   end <num_estimates>
// ReadRobotEstimates throws datasets::DataFileError naming the file, the line
// and the field for anything else (a missing file, a truncated record or
// file, an unknown group, a count that differs, a record out of place).
#ifndef DCLIPSE_EXPERIMENTS_ROBOT_PROCESS_H_
#define DCLIPSE_EXPERIMENTS_ROBOT_PROCESS_H_

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "comm/dds_node.h"
#include "experiments/distributed.h"
#include "experiments/estimator.h"
#include "experiments/robot_stream.h"

namespace dclipse::experiments {

struct RobotProcessOptions {
  std::vector<double> eval_times;
  comm::DdsOptions dds;  // its session: the run's, shared with the coordinator
  std::chrono::milliseconds start_timeout{60000};
  std::chrono::milliseconds timeout{30000};
};

struct RobotEstimates {
  int observer = 0;
  std::vector<double> times;
  std::vector<TrackedBelief> beliefs;  // by target, ascending
  CommunicationTotals communication;   // what this robot sent (no losses, no wall time)
  std::map<std::string, long> rejected;
  long ticks = 0;
};

// Runs the robot of `stream` to the coordinator's finish with `estimator`'s
// strategy and options. Throws std::invalid_argument if the estimator loses
// messages or an evaluation finds a belief at another time
// (DistributedEstimator::BeliefToEvaluate), std::runtime_error if DDS fails
// or a sample does not arrive in time (comm/lockstep.h).
RobotEstimates RunLockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options);

void WriteRobotEstimates(const RobotEstimates& estimates, const std::string& path);
RobotEstimates ReadRobotEstimates(const std::string& path);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ROBOT_PROCESS_H_
