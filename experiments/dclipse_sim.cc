// dclipse_sim: the paper's 2D simulation study (scenarios S1 and S2) as a
// Monte Carlo run of the chosen estimators on the same data, writing
// summary.json, time series and (with --plot) figures into --output_dir.
//
//   dclipse_sim --scenario=S1 --num_robots=3 --trials=20 --output_dir=out
//   dclipse_sim --flagfile=saved.flags
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gflags/gflags.h>
#include <glog/logging.h>

#include "consensus/ci.h"
#include "datasets/sim2d.h"
#include "experiments/centralized.h"
#include "experiments/distributed.h"
#include "experiments/results.h"
#include "experiments/sim2d_trial.h"
#include "experiments/study.h"

namespace {

const dclipse::datasets::Sim2dConfig kDefaults;

}  // namespace

DEFINE_string(scenario, "S1", "S1 (GPS on robot 1, star graph) or S2 (4 robots, Fig. 1 graph)");
DEFINE_int32(num_robots, 3, "team size N (S1: >= 2; S2: 4)");
DEFINE_int32(trials, 10, "Monte Carlo trials M");
DEFINE_double(duration_s, kDefaults.duration_s, "length of each trial, s");
DEFINE_uint64(seed, 1, "seed of every random draw; trial m uses (seed, m)");
DEFINE_string(estimators, "centralized,batch,proposed,proposed_no_passive,sota,sota_no_passive",
              "comma list of: centralized, batch, proposed, proposed_no_passive, sota, "
              "sota_no_passive");
DEFINE_string(omega, "trace",
              "CI weight of the proposed method: trace or logdet (minimize the fused "
              "covariance's trace or log-determinant), or a fixed value in (0, 1)");
DEFINE_int32(threads, 0, "worker threads for the trials (0: all cores)");
DEFINE_string(output_dir, "", "result directory (default results/<scenario>_N<num_robots>)");
DEFINE_bool(plot, true, "draw the figures with experiments/plots/plot_results.py");
DEFINE_bool(progress, true, "print a progress line on stderr");
DEFINE_double(eval_rate_hz, 50.0, "rate at which estimates are compared with the truth, Hz");
DEFINE_double(comm_rate_hz, kDefaults.comm_rate_hz, "rate at which the schedule is cycled, Hz");
DEFINE_bool(ranges_initiator_only, kDefaults.ranges_initiator_only,
            "each inter-robot range reaches only its initiator (the lower id)");
DEFINE_double(gyro_std, kDefaults.gyro_std, "gyroscope noise std per sample, rad/s");
DEFINE_double(speed_std, kDefaults.speed_std, "wheel-odometry speed noise std per sample, m/s");
DEFINE_double(lateral_std, kDefaults.lateral_std, "true lateral slip std per sample, m/s");
DEFINE_double(range_std, kDefaults.range_std, "UWB range noise std, m");
DEFINE_double(gps_std, kDefaults.gps_std, "GPS position noise std per axis, m");
DEFINE_double(initial_heading_std, kDefaults.initial_heading_std,
              "initial belief heading std, rad");
DEFINE_double(initial_position_std, kDefaults.initial_position_std,
              "initial belief position std per axis, m");
DEFINE_double(gate_probability, 0.99,
              "chi-square gate probability of the EKF updates (>= 1 disables gating)");

namespace dclipse::experiments {
namespace {

// A bad flag value: the message names the flag and its value.
struct FlagError {
  std::string message;
};

template <class T>
std::string Show(const std::string& flag, const T& value) {
  std::ostringstream out;
  out << "--" << flag << "=" << value;
  return out.str();
}

void RequirePositive(const std::string& flag, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw FlagError{Show(flag, value) + ": must be finite and > 0"};
  }
}

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> items;
  std::stringstream stream(list);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  return items;
}

std::vector<std::unique_ptr<Estimator>> MakeEstimators() {
  const std::vector<std::string> known = {"centralized",         "batch", "proposed",
                                          "proposed_no_passive", "sota",  "sota_no_passive"};
  consensus::CiOptions ci;
  try {
    ci = consensus::ParseCiOptions(FLAGS_omega);
  } catch (const std::invalid_argument& e) {
    throw FlagError{Show("omega", FLAGS_omega) + ": " + e.what()};
  }
  std::vector<std::unique_ptr<Estimator>> estimators;
  std::set<std::string> seen;
  filters::EkfOptions ekf_options;
  ekf_options.default_gate_probability = FLAGS_gate_probability;
  for (const std::string& name : SplitList(FLAGS_estimators)) {
    if (!seen.insert(name).second) {
      throw FlagError{Show("estimators", FLAGS_estimators) + ": '" + name + "' is listed twice"};
    }
    if (name == "centralized") {
      estimators.push_back(std::make_unique<CentralizedEkf>(ekf_options));
    } else if (name == "batch") {
      estimators.push_back(std::make_unique<CentralizedBatch>());
    } else if (std::find(known.begin(), known.end(), name) != known.end()) {
      estimators.push_back(DistributedEstimator::Make(name, ci, ekf_options));
    } else {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw FlagError{Show("estimators", FLAGS_estimators) + ": unknown estimator '" + name +
                      "' (known: " + list + ")"};
    }
  }
  if (estimators.empty()) throw FlagError{Show("estimators", FLAGS_estimators) + ": empty list"};
  return estimators;
}

// "Sim2dConfig.<field> = <value>: <why>" names a field that every flag
// copied into the configuration shares its name with: report the flag.
std::string ConfigErrorAsFlagError(const std::string& message) {
  const std::string prefix = "Sim2dConfig.";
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
  return "invalid configuration: " + message;
}

datasets::Sim2dConfig MakeConfig() {
  if (FLAGS_scenario != "S1" && FLAGS_scenario != "S2") {
    throw FlagError{Show("scenario", FLAGS_scenario) + ": expected S1 or S2"};
  }
  datasets::Sim2dConfig config;
  try {
    config = datasets::Scenario(FLAGS_scenario, FLAGS_num_robots);
  } catch (const std::invalid_argument& e) {
    throw FlagError{Show("num_robots", FLAGS_num_robots) + ": " + e.what()};
  }
  RequirePositive("duration_s", FLAGS_duration_s);
  // The estimators' noise models must be positive definite.
  RequirePositive("gyro_std", FLAGS_gyro_std);
  RequirePositive("speed_std", FLAGS_speed_std);
  RequirePositive("lateral_std", FLAGS_lateral_std);
  RequirePositive("range_std", FLAGS_range_std);
  RequirePositive("gps_std", FLAGS_gps_std);
  RequirePositive("initial_heading_std", FLAGS_initial_heading_std);
  RequirePositive("initial_position_std", FLAGS_initial_position_std);
  RequirePositive("comm_rate_hz", FLAGS_comm_rate_hz);
  RequirePositive("eval_rate_hz", FLAGS_eval_rate_hz);
  RequirePositive("gate_probability", FLAGS_gate_probability);
  config.duration_s = FLAGS_duration_s;
  config.comm_rate_hz = FLAGS_comm_rate_hz;
  config.ranges_initiator_only = FLAGS_ranges_initiator_only;
  config.gyro_std = FLAGS_gyro_std;
  config.speed_std = FLAGS_speed_std;
  config.lateral_std = FLAGS_lateral_std;
  config.range_std = FLAGS_range_std;
  config.gps_std = FLAGS_gps_std;
  config.initial_heading_std = FLAGS_initial_heading_std;
  config.initial_position_std = FLAGS_initial_position_std;
  try {
    datasets::Validate(config);
  } catch (const std::invalid_argument& e) {
    throw FlagError{ConfigErrorAsFlagError(e.what())};
  }
  try {
    EvaluationTimes(config.duration_s, config.odometry_rate_hz, FLAGS_eval_rate_hz);
  } catch (const std::invalid_argument& e) {
    throw FlagError{Show("eval_rate_hz", FLAGS_eval_rate_hz) + ": " + e.what()};
  }
  return config;
}

std::map<std::string, std::string> OwnFlags() {
  std::vector<gflags::CommandLineFlagInfo> all;
  gflags::GetAllFlags(&all);
  std::map<std::string, std::string> flags;
  for (const gflags::CommandLineFlagInfo& flag : all) {
    if (flag.filename.find("dclipse_sim") != std::string::npos) {
      flags[flag.name] = flag.current_value;
    }
  }
  return flags;
}

std::string Quote(const std::string& path) {
  std::string quoted = "'";
  for (char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

int Main() {
  if (FLAGS_trials < 1) throw FlagError{Show("trials", FLAGS_trials) + ": must be >= 1"};
  if (FLAGS_threads < 0) throw FlagError{Show("threads", FLAGS_threads) + ": must be >= 0"};
  const datasets::Sim2dConfig config = MakeConfig();
  const std::vector<std::unique_ptr<Estimator>> estimators = MakeEstimators();
  const std::string output_dir = FLAGS_output_dir.empty() ? "results/" + FLAGS_scenario + "_N" +
                                                                std::to_string(config.num_robots)
                                                          : FLAGS_output_dir;

  StudyOptions options;
  options.make_trial = Sim2dTrials(config, FLAGS_seed);
  options.eval_times =
      EvaluationTimes(config.duration_s, config.odometry_rate_hz, FLAGS_eval_rate_hz);
  options.trials = FLAGS_trials;
  options.threads = FLAGS_threads;
  options.progress = FLAGS_progress ? &std::cerr : nullptr;
  std::cerr << "dclipse_sim: " << FLAGS_scenario << " N = " << config.num_robots << ", "
            << FLAGS_trials << " trials of " << config.duration_s << " s, estimators "
            << FLAGS_estimators << "\n";
  const StudyResult result = RunStudy(options, estimators);

  RunInfo info;
  info.scenario = FLAGS_scenario;
  info.num_robots = config.num_robots;
  info.trials = FLAGS_trials;
  info.seed = FLAGS_seed;
  info.duration_s = config.duration_s;
  info.flags = OwnFlags();
  WriteResults(output_dir, info, result);
  PrintReport(result, std::cout);
  std::cout << "\nwall time " << result.wall_time_s << " s on " << result.threads
            << " threads; results in " << output_dir << "\n";
  if (FLAGS_plot) {
    const std::string command =
        Quote(DCLIPSE_PYTHON) + " " + Quote(DCLIPSE_PLOT_SCRIPT) + " " + Quote(output_dir);
    const int status = std::system(command.c_str());
    if (status != 0) {
      std::cerr << "dclipse_sim: plotting failed (" << command << ")\n";
      return 1;
    }
    std::cout << "figures in " << output_dir << "/figures\n";
  }
  return 0;
}

}  // namespace
}  // namespace dclipse::experiments

int main(int argc, char** argv) {
  gflags::SetUsageMessage("the paper's 2D simulation study; see README.md");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::cerr << "dclipse_sim: unexpected argument '" << argv[1] << "' (flags are --name=value)\n";
    return 2;
  }
  try {
    return dclipse::experiments::Main();
  } catch (const dclipse::experiments::FlagError& e) {
    std::cerr << "dclipse_sim: " << e.message << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dclipse_sim: error: " << e.what() << "\n";
    return 1;
  }
}
