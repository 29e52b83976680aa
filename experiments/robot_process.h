// One robot in a process of its own (issue 15's `dclipse_robot`): it reads
// its stream (experiments/robot_stream.h), runs the same agent, strategy and
// per-robot protocol rules as the in-process simulation
// (consensus::RobotProtocol, built as DistributedEstimator::Run builds
// them) and talks to the other robots over Cyclone DDS (comm/dds_node.h).
// Its synchronization points are the team's RMI rounds (its stream's round
// records) and exchange slots; at a point (s, t) it processes its own
// events with sequence numbers below s, evaluating before each as Replay
// does; then, if an RMI round is due at t, it writes its RMI sample (empty if
// it has no RMI: every robot writes one per round, so that sample numbers
// are the round's) and applies the RMIs addressed to it in sender order; if
// s is an exchange slot, the partners write their messages (addressed to the
// partner and the listeners), every robot awaits both and concludes the
// exchange with those addressed to it. After the last point it processes the
// rest of its events and evaluations. Two clock modes:
//
//   lockstep   (RunLockstepRobot) it steps with the coordinator
//              (comm/lockstep.h): a point is processed on the coordinator's
//              tick, after which the robot acknowledges with its next point;
//              a sample that does not arrive within the timeout stops the
//              run. Every agent sees the operations of the in-process run in
//              the same order with the same message bits: its estimates
//              equal the simulation's to the bit (robot_process_test).
//   real time  (RunRealTimeRobot) no coordinator: the robots agree on the
//              start (comm/real_time.h) and each replays its stream at the
//              wall clock's rate times `real_time_factor`, each point at its
//              own wall time; another robot's sample is awaited until the
//              point's wall time plus the deadline (--message_deadline_s),
//              and one that has not come by then is missed (and dropped if
//              it comes later). A robot
//              that misses `silent_points` samples in a row of another is
//              taken to have stopped: it is reported (logged, and in the
//              estimates file with the trial time), its samples are no
//              longer awaited, and measurements of it are rejected
//              ("measurement/robot_stopped") rather than fused against a
//              belief that only zero RMIs have carried.
//
// Loss and delay (both modes): with the estimator's loss probabilities
// (--rmi_loss_probability, --consensus_loss_probability) and delay model
// (--message_delay_s, --message_deadline_s; consensus/lossy_transport.h) a
// robot drops each delivery addressed to it with that probability, or as
// late when its drawn delay exceeds the deadline, and in real time waits
// for one delayed within it until the point's wall time plus the delay. The
// draws come from the robot's own generator, seeded by the trial's key and
// its id: a run is reproducible, but its draws are not the in-process
// LossyTransport's. With `corrupt_probability` (--corrupt_probability) a
// robot cuts each message it writes short by its last byte with that
// probability (its own generator again): every receiver rejects it
// ("rmi/undecodable", "consensus/undecodable", logged), and its belief is
// what it would be had the message not come. Differences by design: a
// message that does not decode is dropped by the robots that could not
// decode it only (the team's Protocol drops the exchange for everyone).
//
// The estimates file: text, one record a line, doubles as the shortest
// decimal that reads back to the same bits:
//   dclipse.robot_estimates.v2
//   observer <id>
//   trial <seed> <index>         (the stream's trial key)
//   times <count> <t..>
//   communication <messages> <bytes> <consensus_bytes> <exchanges> <lost> <exchange_seconds>
//                                (what this robot sent: its RMIs and consensus
//                                 messages, their sizes, the exchanges it was
//                                 a partner of; the deliveries to it that were
//                                 lost or missed; the wall time it spent in
//                                 exchanges, as partner or listener, waiting
//                                 for messages included; the team's totals
//                                 are the sums, exchanges counted by both
//                                 partners)
//   rejected <reason> <count>    (zero or more: inputs rejected, "type/reason")
//   stopped <robot> <time>       (zero or more: robots taken to have stopped)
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
#include <ostream>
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
  std::chrono::milliseconds timeout{30000};  // lockstep
  // Real time (the deadline after a point's wall time is the estimator's
  // message_delay().deadline_s):
  double real_time_factor = 1.0;  // trial seconds per wall second, > 0
  int silent_points = 5;          // missed in a row: stopped
  std::chrono::milliseconds start_margin{500};
  std::ostream* progress = nullptr;  // real time: a line about once a second
  // Faults: each message this robot writes cut short with this probability.
  double corrupt_probability = 0.0;
};

struct RobotEstimates {
  int observer = 0;
  Trial::Key key;
  std::vector<double> times;
  std::vector<TrackedBelief> beliefs;  // by target, ascending
  // What this robot sent, the deliveries to it lost or missed, and its
  // wall time in exchanges.
  CommunicationTotals communication;
  std::map<std::string, long> rejected;
  std::map<int, double> stopped;  // robot: the trial time it was taken to have stopped
  long points = 0;                // synchronization points processed
  long slots = 0;                 // of which exchange slots (not in the file)
  double lag_s = 0.0;             // real time: the most a point started after its wall time
};

// Runs the robot of `stream` to the coordinator's finish with `estimator`'s
// strategy and options. Throws std::invalid_argument if an evaluation finds
// a belief at another time (DistributedEstimator::BeliefToEvaluate),
// std::runtime_error if DDS fails or a sample does not arrive in time
// (comm/lockstep.h).
RobotEstimates RunLockstepRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options);
// Runs the robot of `stream` in real time to the end of its stream. Throws
// std::invalid_argument for a real_time_factor or silent_points that is not
// positive, std::runtime_error if DDS fails or the team does not
// start (comm/real_time.h).
RobotEstimates RunRealTimeRobot(const RobotStream& stream, const DistributedEstimator& estimator,
                                const RobotProcessOptions& options);

void WriteRobotEstimates(const RobotEstimates& estimates, const std::string& path);
RobotEstimates ReadRobotEstimates(const std::string& path);

// The estimates that robot processes wrote for one trial, as the estimator
// `name` whose Run hands them to the study (dclipse_sim --robot_estimates),
// so that they are scored against the trial's truth and written in the
// usual result files: the robots' beliefs (a robot that left no file, e.g.
// one killed, has none), their communication summed, their rejections
// merged, and per stopped robot r "stopped/robot_<r>": the robots that
// took it to have stopped. Run throws std::invalid_argument naming the file
// unless its trial key and evaluation times are the trial's and each
// observer is 1..N and appears once.
class RobotProcessesEstimator final : public Estimator {
 public:
  RobotProcessesEstimator(std::string name, std::vector<std::string> paths);
  std::string name() const override { return name_; }
  std::string kind() const override { return "distributed"; }
  bool communicates() const override { return true; }
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

 private:
  std::string name_;
  std::vector<std::string> paths_;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ROBOT_PROCESS_H_
