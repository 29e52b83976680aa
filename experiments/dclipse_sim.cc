// dclipse_sim: the paper's simulation studies as a Monte Carlo run of the
// chosen estimators on the same data, writing summary.json, time series and
// (with --plot) figures into --output_dir: the 2D scenarios S1 and S2 of its
// simulation section (datasets/sim2d.h), and miluv_0b, the 3D quadrotor team
// of its experiment simulated (datasets/sim3d.h).
//
//   dclipse_sim --scenario=S1 --num_robots=3 --trials=20 --output_dir=out
//   dclipse_sim --scenario=miluv_0b --comm_rate_hz=2 --trials=100
//   dclipse_sim --flagfile=saved.flags
//   dclipse_sim --write_robot_streams=streams   (also trial 0's per-robot streams)
//   mpirun -n 4 dclipse_sim --trials=200     (the trials over 4 processes)
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "datasets/csv.h"
#include "datasets/sim2d.h"
#include "datasets/sim3d.h"
#include "experiments/cli.h"
#include "experiments/mpi_trials.h"
#include "experiments/sim2d_flags.h"
#include "experiments/simulated_trial.h"
#include "experiments/study.h"

namespace {

const dclipse::datasets::Sim2dConfig kDefaults;

}  // namespace

DEFINE_string(scenario, "S1",
              "S1 (2D, GPS on robot 1, star graph), S2 (2D, 4 robots, Fig. 1 graph) or miluv_0b "
              "(3D, three quadrotors as in the paper's experiment: robots 2 and 3 range to six "
              "anchors, edges (1,2), (1,3))");
DEFINE_int32(num_robots, 3, "team size N (S1: >= 2; S2: 4; miluv_0b: 3)");
DEFINE_int32(trials, 10, "Monte Carlo trials M");
DEFINE_double(duration_s, kDefaults.duration_s, "length of each trial, s");
DEFINE_double(eval_rate_hz, 0.0,
              "rate at which estimates are compared with the truth, Hz; 0: the scenario's (S1, "
              "S2: 50; miluv_0b: 4, its inter-robot ranging epochs)");
DEFINE_double(comm_rate_hz, 0.0,
              "rate at which the schedule is cycled, Hz; 0: the scenario's (S1, S2: 10; "
              "miluv_0b: 3, the paper's experiment also ran 2)");
DEFINE_bool(ranges_initiator_only, kDefaults.ranges_initiator_only,
            "each inter-robot range reaches only its initiator");
namespace dclipse::experiments {
namespace {

using cli::RequirePositive;
using cli::Show;

// "Sim2dConfig.<field> = <value>: <why>" (or Sim3dConfig) names a field
// that every flag copied into the configuration shares its name with: report
// the flag.
std::string ConfigErrorAsFlagError(const std::string& message) {
  for (const std::string prefix : {"Sim2dConfig.", "Sim3dConfig."}) {
    const size_t start = message.find(prefix);
    const size_t end = message.find(" = ", start);
    const size_t why = message.find(": ", end);
    if (start != std::string::npos && end != std::string::npos && why != std::string::npos) {
      const std::string field = message.substr(start + prefix.size(), end - start - prefix.size());
      std::string value;
      if (gflags::GetCommandLineOption(field.c_str(), &value)) {
        return "--" + field + "=" + value + message.substr(why);
      }
    }
  }
  return "invalid configuration: " + message;
}

bool IsSet(const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; }

// A flag whose 0 means the scenario's value.
double OrScenarios(const char* flag, double value, double scenario_value) {
  if (value == 0.0) return scenario_value;
  RequirePositive(flag, value);
  return value;
}

// What differs between the scenarios: the trials, their evaluation times,
// the CI weight's default.
struct Scenario {
  std::function<std::unique_ptr<Trial>(int)> make_trial;
  std::vector<double> eval_times;
  int num_robots = 0;
  double duration_s = 0.0;
  std::string omega;
};

template <class Config>
void ValidateAsFlags(const Config& config) {
  try {
    datasets::Validate(config);
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError{ConfigErrorAsFlagError(e.what())};
  }
}

std::vector<double> EvaluationTimesAsFlag(double duration_s, double grid_rate_hz, double rate_hz) {
  try {
    return EvaluationTimes(duration_s, grid_rate_hz, rate_hz);
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError{Show("eval_rate_hz", rate_hz) + ": " + e.what()};
  }
}

Scenario Make2dScenario() {
  datasets::Sim2dConfig config;
  try {
    config = datasets::Scenario(FLAGS_scenario, FLAGS_num_robots);
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError{Show("num_robots", FLAGS_num_robots) + ": " + e.what()};
  }
  cli::ApplySim2dFlags(&config);
  config.duration_s = FLAGS_duration_s;
  config.comm_rate_hz = OrScenarios("comm_rate_hz", FLAGS_comm_rate_hz, config.comm_rate_hz);
  config.ranges_initiator_only = FLAGS_ranges_initiator_only;
  ValidateAsFlags(config);
  Scenario scenario;
  scenario.eval_times =
      EvaluationTimesAsFlag(config.duration_s, config.odometry_rate_hz,
                            OrScenarios("eval_rate_hz", FLAGS_eval_rate_hz, 50.0));
  scenario.make_trial = SimulatedTrials(config, FLAGS_seed);
  scenario.num_robots = config.num_robots;
  scenario.duration_s = config.duration_s;
  scenario.omega = "trace";  // the paper's simulations
  return scenario;
}

Scenario Make3dScenario() {
  for (const std::string& flag : cli::Sim2dFlagNames()) {
    if (IsSet(flag.c_str())) {
      throw cli::UsageError{"--" + flag + " is a sensor of the 2D scenarios S1 and S2; " +
                            FLAGS_scenario + " has MILUV's sensors"};
    }
  }
  if (FLAGS_num_robots != 3) {
    throw cli::UsageError{Show("num_robots", FLAGS_num_robots) + ": " + FLAGS_scenario +
                          " has 3 robots"};
  }
  datasets::Sim3dConfig config = datasets::Scenario3d(FLAGS_scenario);
  config.duration_s = FLAGS_duration_s;
  config.comm_rate_hz = OrScenarios("comm_rate_hz", FLAGS_comm_rate_hz, config.comm_rate_hz);
  config.ranges_initiator_only = FLAGS_ranges_initiator_only;
  ValidateAsFlags(config);
  Scenario scenario;
  scenario.eval_times = EvaluationTimesAsFlag(
      config.duration_s, config.imu_rate_hz,
      OrScenarios("eval_rate_hz", FLAGS_eval_rate_hz, config.inter_robot_range_rate_hz));
  scenario.make_trial = SimulatedTrials(config, FLAGS_seed);
  scenario.num_robots = config.num_robots;
  scenario.duration_s = config.duration_s;
  scenario.omega = "0.5";  // the paper's experiments: a fixed weight
  return scenario;
}

Scenario MakeScenario() {
  RequirePositive("duration_s", FLAGS_duration_s);
  if (FLAGS_scenario == "S1" || FLAGS_scenario == "S2") return Make2dScenario();
  if (FLAGS_scenario == "miluv_0b") return Make3dScenario();
  throw cli::UsageError{Show("scenario", FLAGS_scenario) + ": expected S1, S2 or miluv_0b"};
}

int Main() {
  if (FLAGS_trials < 1) throw cli::UsageError{Show("trials", FLAGS_trials) + ": must be >= 1"};
  const Scenario scenario = MakeScenario();
  cli::WriteRobotStreamsIfAsked(
      "dclipse_sim", [&] { return scenario.make_trial(0); }, scenario.eval_times);
  const std::vector<std::unique_ptr<Estimator>> estimators =
      cli::EstimatorsToRun(scenario.omega, FLAGS_trials);
  const std::string output_dir = FLAGS_output_dir.empty() ? "results/" + FLAGS_scenario + "_N" +
                                                                std::to_string(scenario.num_robots)
                                                          : FLAGS_output_dir;
  StudyOptions options;
  options.make_trial = scenario.make_trial;
  options.eval_times = scenario.eval_times;
  options.trials = FLAGS_trials;
  cli::Messages() << "dclipse_sim: " << FLAGS_scenario << " N = " << scenario.num_robots << ", "
                  << FLAGS_trials << " trials of " << scenario.duration_s << " s, estimators "
                  << FLAGS_estimators << "\n";
  const StudyResult result = cli::Run(options, estimators);

  RunInfo info;
  info.scenario = FLAGS_scenario;
  info.num_robots = scenario.num_robots;
  info.trials = FLAGS_trials;
  info.seed = FLAGS_seed;
  info.duration_s = scenario.duration_s;
  return cli::Report("dclipse_sim", result, info, output_dir);
}

}  // namespace
}  // namespace dclipse::experiments

int main(int argc, char** argv) {
  return dclipse::experiments::cli::Main(
      argc, argv, "dclipse_sim", "the paper's simulation studies (2D and 3D); see README.md",
      dclipse::experiments::Main);
}
