// dclipse_robot: one robot of a team in a process of its own, talking to the
// others over Cyclone DDS, in lockstep with a coordinator or in real time
// (issue 15; experiments/robot_process.h, comm/lockstep.h and
// comm/real_time.h have the protocol, scripts/run_robots.sh starts a team).
//
//   dclipse_robot --id=2 --stream=streams/robot_2.stream --output=out/robot_2.estimates
//                 --eval_times=streams/evaluation_times --session=run42
//                 --estimators=proposed                                    (one line)
//   dclipse_robot --mode=coordinator --num_robots=3 --session=run42
//   dclipse_robot --clock=real_time --id=2 ... (no coordinator)
//
// Every process of a run needs the same --session (the DDS partition) and
// CYCLONEDDS_URI (comm/loopback.xml on one machine). A robot takes the
// estimator flags of dclipse_sim (--estimators: exactly one distributed
// estimator, --omega, --passive_fusion, --passive_omega, --gate_probability)
// and must be given the same values as the simulation it is to reproduce,
// and the study's evaluation times (--eval_times, the file that
// --write_robot_streams writes beside the streams).
// --rmi_loss_probability and --consensus_loss_probability make the robot
// lose deliveries to it at random (experiments/robot_process.h, Loss).
// Exit status: 0 done, 2 a bad flag or a bad stream, 1 anything else (a
// robot that stopped answering: the others time out).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "comm/lockstep.h"
#include "datasets/csv.h"
#include "experiments/cli.h"
#include "experiments/distributed.h"
#include "experiments/robot_process.h"
#include "experiments/robot_stream.h"

DEFINE_string(mode, "robot", "robot or coordinator");
DEFINE_string(clock, "lockstep",
              "robot: lockstep (with the coordinator) or real_time (at the wall clock's rate)");
DEFINE_double(real_time_factor, 1.0, "real_time: trial seconds replayed per wall second");
DEFINE_double(corrupt_probability, 0.0,
              "faults: the probability that a message this robot writes is cut short, which "
              "no receiver decodes");
DEFINE_int32(silent_points, 5,
             "real_time: samples of a robot missed in a row before it is taken to have stopped");
DEFINE_int32(id, 0, "robot: its id, 1..N");
DEFINE_string(stream, "", "robot: its stream (dclipse_sim --write_robot_streams)");
DEFINE_string(output, "", "robot: its estimates file (experiments/robot_process.h)");
DEFINE_int32(num_robots, 0, "coordinator: the team's size N");
DEFINE_string(session, "", "the run's DDS partition, the same for every process of a run");
DEFINE_string(eval_times, "",
              "robot: the study's evaluation times (the evaluation_times file that "
              "--write_robot_streams writes beside the streams)");
DEFINE_double(timeout_s, 30.0, "how long a process waits for another's sample before it stops");
DEFINE_double(start_timeout_s, 60.0, "how long a process waits for the others to start");

namespace dclipse::experiments {
namespace {

using cli::Show;
using cli::UsageError;

std::chrono::milliseconds Millis(const std::string& flag, double seconds) {
  cli::RequirePositive(flag, seconds);
  return std::chrono::milliseconds(static_cast<long>(seconds * 1000.0));
}

comm::DdsOptions DdsOptionsOfFlags() {
  if (FLAGS_session.empty()) throw UsageError{"--session is required"};
  comm::DdsOptions dds;
  dds.session = FLAGS_session;
  dds.delivery_timeout = Millis("start_timeout_s", FLAGS_start_timeout_s);
  return dds;
}

int Coordinate() {
  comm::CoordinatorOptions options;
  if (FLAGS_num_robots < 1) {
    throw UsageError{Show("num_robots", FLAGS_num_robots) + ": must be >= 1"};
  }
  options.num_robots = FLAGS_num_robots;
  options.dds = DdsOptionsOfFlags();
  options.start_timeout = Millis("start_timeout_s", FLAGS_start_timeout_s);
  options.timeout = Millis("timeout_s", FLAGS_timeout_s);
  options.progress = &std::cerr;
  const long ticks = comm::RunCoordinator(options);
  std::cerr << "dclipse_robot: coordinator: " << ticks << " ticks, every robot done\n";
  return 0;
}

int RunRobot() {
  if (FLAGS_stream.empty()) throw UsageError{"--stream is required"};
  if (FLAGS_output.empty()) throw UsageError{"--output is required"};
  const std::vector<std::unique_ptr<Estimator>> estimators = cli::MakeEstimators("trace");
  const auto* estimator = dynamic_cast<const DistributedEstimator*>(estimators.front().get());
  if (estimators.size() != 1 || estimator == nullptr) {
    throw UsageError{Show("estimators", FLAGS_estimators) +
                     ": a robot runs one distributed estimator"};
  }
  if (FLAGS_clock != "lockstep" && FLAGS_clock != "real_time") {
    throw UsageError{Show("clock", FLAGS_clock) + ": expected lockstep or real_time"};
  }
  RobotProcessOptions options;
  cli::RequirePositive("real_time_factor", FLAGS_real_time_factor);
  options.real_time_factor = FLAGS_real_time_factor;
  if (FLAGS_silent_points < 1) {
    throw UsageError{Show("silent_points", FLAGS_silent_points) + ": must be >= 1"};
  }
  options.silent_points = FLAGS_silent_points;
  if (!(FLAGS_corrupt_probability >= 0.0 && FLAGS_corrupt_probability <= 1.0)) {
    throw UsageError{Show("corrupt_probability", FLAGS_corrupt_probability) +
                     ": must be in [0, 1]"};
  }
  options.corrupt_probability = FLAGS_corrupt_probability;
  options.progress = &std::cerr;
  if (FLAGS_eval_times.empty()) throw UsageError{"--eval_times is required"};
  options.eval_times = ReadEvaluationTimes(FLAGS_eval_times);
  options.dds = DdsOptionsOfFlags();
  options.start_timeout = Millis("start_timeout_s", FLAGS_start_timeout_s);
  options.timeout = Millis("timeout_s", FLAGS_timeout_s);
  const RobotStream stream = ReadRobotStream(FLAGS_stream);
  if (stream.start.robot != FLAGS_id) {
    throw UsageError{Show("id", FLAGS_id) + ": " + FLAGS_stream + " is robot " +
                     std::to_string(stream.start.robot) + "'s stream"};
  }
  const RobotEstimates estimates = FLAGS_clock == "real_time"
                                       ? RunRealTimeRobot(stream, *estimator, options)
                                       : RunLockstepRobot(stream, *estimator, options);
  WriteRobotEstimates(estimates, FLAGS_output);
  std::cerr << "dclipse_robot: robot " << FLAGS_id << ": " << estimates.points << " points ("
            << FLAGS_clock << ", at most " << estimates.lag_s << " s late), "
            << estimates.communication.deliveries_lost << " deliveries lost or missed, "
            << 1e6 * estimates.communication.exchange_seconds /
                   static_cast<double>(std::max(1L, estimates.slots))
            << " us per exchange slot, " << estimates.communication.messages << " messages sent ("
            << estimates.communication.bytes << " bytes), estimates in " << FLAGS_output << "\n";
  for (const auto& [robot, time] : estimates.stopped) {
    std::cerr << "dclipse_robot: robot " << FLAGS_id << ": robot " << robot
              << " stopped answering at t = " << time << " s\n";
  }
  for (const auto& [reason, count] : estimates.rejected) {
    std::cerr << "dclipse_robot: robot " << FLAGS_id << ": rejected " << reason << ": " << count
              << "\n";
  }
  return 0;
}

int Main() {
  if (FLAGS_mode == "coordinator") return Coordinate();
  if (FLAGS_mode == "robot") return RunRobot();
  throw UsageError{Show("mode", FLAGS_mode) + ": expected robot or coordinator"};
}

}  // namespace
}  // namespace dclipse::experiments

int main(int argc, char** argv) {
  gflags::SetCommandLineOptionWithMode("estimators", "proposed", gflags::SET_FLAGS_DEFAULT);
  // What a robot drops, misses or rejects, and a robot it takes to have
  // stopped, are warnings its log must show.
  gflags::SetCommandLineOptionWithMode("logtostderr", "true", gflags::SET_FLAGS_DEFAULT);
  return dclipse::experiments::cli::Main(
      argc, argv, "dclipse_robot", "one robot over DDS, or the lockstep coordinator; see README.md",
      dclipse::experiments::Main, [](const std::exception& e) {
        return dynamic_cast<const dclipse::datasets::DataFileError*>(&e) != nullptr;
      });
}
