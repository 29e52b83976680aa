// One robot's share of a trial (experiments/trial.h), what a robot that runs
// as its own process reads: what it needs at the start, and the events it
// sees, in the team's order.
//
//   start   its id, the team's size, the trial's key (seed, index), every
//           robot's model (the agent propagates its neighbours with theirs),
//           the communication graph's edges in schedule order, and the shared
//           initial belief of its full state (CommGraph::FullState);
//   events  its own inputs, the measurements it has (it is one of their
//           observers; the record lists all of them) and every exchange slot,
//           each with its sequence number: its index in the trial's event
//           stream, from 0. The numbers order the union of the robots'
//           streams as the trial's events, ties included, and identify an
//           event that several streams hold (a range both robots heard, a
//           slot).
//
// The file: text, one record a line, fields separated by one or more blanks,
// the first field the record's tag. Doubles are written as the shortest
// decimal that reads back to the same bits (datasets::FormatDouble), so a
// stream reads back bit for bit; integers are decimal. In this order:
//
//   dclipse.robot_stream.v1
//   robot <id>
//   team <num_robots>
//   trial <seed> <index>
//   model <r> planar_unicycle <gyro_std> <speed_std> <lateral_std> <zero_rmi_rate x3>
//   model <r> imu <gyro_density> <accel_density> <gyro_bias_walk> <accel_bias_walk>
//                 <gravity x3> <zero_rmi_rate x15>
//                                       (one model per robot, r = 1..N in order;
//                                        zero_rmi_rate: the zero RMI's variance
//                                        rate, consensus/robot_model.h)
//   edge <i> <j>                        (zero or more, schedule order)
//   belief <num_blocks> <dim>
//   block <robot> <part> <step> <group> <ambient_size> <values..>
//                                       (num_blocks of them; group SO2, SE2, SO3,
//                                        SE3, SE23 or Euclidean; values in
//                                        lie::AmbientData's order)
//   covariance <row> <dim values>       (rows 0..dim-1)
//   input <seq> <t> <dt> <size> <u..>   (size 2, [omega, v], for a planar
//                                        robot; 6, [gyro; accel], for an IMU)
//   measurement <seq> <t> <num_observers> <observers..> <factor>
//   slot <seq> <t> <index>
//   round <seq> <t>                     (an RMI round of the team at t, held
//                                        before event <seq>, an inter-robot
//                                        measurement, which this robot need
//                                        not see: see RmiRound)
//   end <num_events>                    (events: inputs, measurements, slots)
//
// where <factor> is <type> <group> and the type's fields (a key is
// <robot> <part> <step>; d = 2 for SE2, 3 for SE3 and SE23):
//
//   range_to_anchor    SE2|SE3|SE23 <key> <range> <variance> <anchor xd> <lever_arm xd>
//   inter_robot_range  SE2|SE3|SE23 <key_i> <key_j> <range> <variance>
//                                   <lever_arm_a xd> <lever_arm_b xd>
//   global_position    SE2|SE3|SE23 <key> <measurement xd> <covariance x(d*d), row-major>
//                                   <lever_arm xd>
//   altitude           SE3|SE23     <key> <measurement> <variance> <bias>
//   altitude_with_bias SE3|SE23     <pose_key> <bias_key> <measurement> <variance>
//
// (the factors of factors/, the simulators' and MILUV's measurements among
// them), each rebuilt with its constructor from these fields, so that its
// Evaluate gives the written factor's bits.
//
// Contract: WriteRobotStream throws std::invalid_argument for a factor or a
// robot model of a kind the format does not have, and datasets::DataFileError
// if the file cannot be written. ReadRobotStream accepts exactly the format
// above and throws datasets::DataFileError naming the file, the line and the
// field (DataFileError's "column"; "" for the line as a whole) for anything
// else: a missing file, a record out of place or of an unknown tag, a record
// with fields missing (truncated) or extra, a malformed or non-finite number,
// an unknown factor type or group, a robot id outside 1..N (the stream's
// robot, an edge's, an observer's, a key's, a block's), a measurement the
// stream's robot does not observe, sequence numbers that do not increase,
// a time before the previous record's (out of order), a round whose sequence
// number is not above the previous record's or an event's below the previous
// round's, a dt or a variance that
// is not positive, an input of another size than its robot's model takes, a
// model, factor or covariance its constructor or lie::RequireCovariance
// rejects, a belief whose blocks are not its robot's full state, no end
// record (a truncated file), an end record whose count differs, or anything
// after it. E.g. `streams/robot_1.stream:412: column "type": unknown factor
// type "bearing" (known: range_to_anchor, inter_robot_range, ...)`.
#ifndef DCLIPSE_EXPERIMENTS_ROBOT_STREAM_H_
#define DCLIPSE_EXPERIMENTS_ROBOT_STREAM_H_

#include <string>
#include <utility>
#include <vector>

#include "consensus/robot_model.h"
#include "experiments/trial.h"
#include "filters/ekf.h"

namespace dclipse::experiments {

struct RobotStart {
  int robot = 0;
  int num_robots = 0;
  Trial::Key key;
  consensus::TeamModels models;  // robot r's at r - 1
  std::vector<std::pair<int, int>> edges;
  filters::Belief initial;  // of its full state
};

struct StreamEvent {
  long sequence = 0;
  TeamEvent event;  // an input's robot is the stream's robot
};

// The team's RMI round schedule (consensus/robot_protocol.h): a round is
// held at every exchange slot and before every inter-robot measurement of
// any robot at an instant with no round yet. The slots are in every robot's
// stream; the rounds before measurements are listed here, the same in every
// robot's stream, so that robots that run on their own clocks
// (experiments/robot_process.h, real time) hold the rounds the team's
// Protocol holds, as robots on a scheduled ranging network know its epochs.
struct RmiRound {
  long sequence = 0;  // of the measurement it precedes
  double time = 0.0;
};

struct RobotStream {
  RobotStart start;
  std::vector<StreamEvent> events;
  std::vector<RmiRound> rounds;  // ascending; a round precedes its event
};

// Every robot's stream of the trial (robot r's at r - 1), from one pass over
// its events. Throws std::invalid_argument if an event names a robot outside
// 1..N.
std::vector<RobotStream> SplitIntoRobotStreams(const Trial& trial);

void WriteRobotStream(const RobotStream& stream, const std::string& path);
RobotStream ReadRobotStream(const std::string& path);

// `dir`/robot_<r>.stream.
std::string RobotStreamPath(const std::string& dir, int robot);

// The study's evaluation times, which a robot process evaluates its belief
// at (they are the simulator's grid, or MILUV's inter-robot measurement
// times), in `dir`/evaluation_times:
//   dclipse.evaluation_times.v1
//   times <count> <t..>          (ascending, from 0, shortest round-trip doubles)
// ReadEvaluationTimes throws datasets::DataFileError naming the file, the
// line and the field for anything else (a missing file or record, a count
// that differs, a non-finite or malformed time, times that do not ascend).
std::string EvaluationTimesPath(const std::string& dir);
void WriteEvaluationTimes(const std::vector<double>& times, const std::string& path);
std::vector<double> ReadEvaluationTimes(const std::string& path);
// Every robot's stream of the trial into `dir` (created if missing), written
// in one pass over the trial's events as they come (its memory does not grow
// with the trial); returns the paths, robot r's at r - 1. Throws as
// SplitIntoRobotStreams and WriteRobotStream do, and datasets::DataFileError
// if the directory cannot be made.
std::vector<std::string> WriteRobotStreams(const Trial& trial, const std::string& dir);

// The team's trial put back together from all its robots' streams: the
// events in sequence order, each once, with its observers; robot r's model
// from robot r's stream; the initial belief of any robots assembled from
// their own streams' blocks (the trial's initial belief is block-diagonal).
// It holds no truth: TruePose throws std::out_of_range.
//
// Throws std::invalid_argument, naming the robots and the event, unless
// there is one stream per robot 1..N and the streams agree: the team's size,
// the key, the edges, every model, each initial belief with the one assembled
// from the robots' own streams, an event several streams hold (its time,
// kind and fields), which every robot that sees it must hold (an input its
// robot, a measurement its observers, a slot every robot), and the rounds,
// which must be the merged events' schedule in every stream.
class StreamedTrial final : public Trial {
 public:
  explicit StreamedTrial(std::vector<RobotStream> streams);

  int num_robots() const override { return static_cast<int>(models_.size()); }
  consensus::TeamModels robot_models() const override { return models_; }
  std::vector<std::pair<int, int>> edges() const override { return edges_; }
  filters::Belief InitialBelief(const std::vector<int>& robots) const override;
  lie::BlockValue TruePose(int robot, double t) const override;
  void ForEachEvent(const std::function<void(const TeamEvent&)>& visit) const override;

 private:
  // Throws unless every stream's rounds are the merged events' schedule.
  void CheckRounds(const std::vector<RobotStream>& streams) const;

  consensus::TeamModels models_;
  std::vector<std::pair<int, int>> edges_;
  std::vector<filters::Belief> own_blocks_;  // robot r's blocks, its marginal, at r - 1
  std::vector<TeamEvent> events_;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_ROBOT_STREAM_H_
