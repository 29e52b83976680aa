// dclipse_miluv: the paper's experiment on a MILUV experiment
// (datasets/miluv.h, experiments/miluv_trial.h): three quadrotors, robots 2
// and 3 ranging to the six anchors, robot 1 only to the others, edges (1,2)
// and (1,3), every estimator, the usual result files and figures.
//
//   dclipse_miluv --miluv_root=/data/miluv --experiment=default_3_random_0b
//   dclipse_miluv --consensus_rate_hz=2 --start_s=10 --duration_s=60
//   dclipse_miluv                      (a synthetic experiment, see --miluv_root)
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gflags/gflags.h>

#include "datasets/miluv.h"
#include "datasets/sim3d.h"
#include "experiments/cli.h"
#include "experiments/miluv_trial.h"
#include "experiments/mpi_trials.h"

DEFINE_string(miluv_root, "",
              "root of a downloaded MILUV data set (its config/ and data/ folders); empty: the "
              "3D simulator generates a synthetic experiment in that layout into "
              "<output_dir>/synthetic_miluv (seed --seed) and the run reads it from there");
DEFINE_string(experiment, "default_3_random_0b", "experiment name (config/experiments.csv)");
DEFINE_double(consensus_rate_hz, 3.0, "rate at which the schedule is cycled, Hz (the paper: 2, 3)");
DEFINE_double(eval_rate_hz, 4.0,
              "rate of the evaluation times, Hz: for each n the first inter-robot range at or "
              "after n / rate (where every belief is current)");
DEFINE_double(start_s, 0.0, "data time at which the run starts, s");
DEFINE_double(duration_s, 0.0,
              "length of the run, s (0: to the end of the data; a synthetic experiment is then "
              "60 s)");

namespace dclipse::experiments {
namespace {

constexpr double kSyntheticDuration = 60.0;

// Writes the simulated paper experiment as a MILUV root; returns the root.
// Under MPI rank 0 writes it and every rank reads it from there.
std::string WriteSyntheticExperiment(const std::string& output_dir) {
  datasets::Sim3dConfig config = datasets::Scenario3d("miluv_0b", FLAGS_consensus_rate_hz);
  config.duration_s =
      FLAGS_start_s + (FLAGS_duration_s > 0.0 ? FLAGS_duration_s : kSyntheticDuration);
  const std::string root = output_dir + "/synthetic_miluv";
  if (mpi::Rank() == 0) {
    datasets::WriteMiluv(
        datasets::FromSimulation(datasets::Simulate(config, FLAGS_seed, 0), FLAGS_experiment),
        root);
  }
  mpi::Barrier();
  cli::Messages() << "dclipse_miluv: no --miluv_root; wrote a synthetic experiment '"
                  << FLAGS_experiment << "' (" << config.duration_s << " s, 3D simulator, seed "
                  << FLAGS_seed << ") to " << root << " and runs on it\n";
  return root;
}

// The trial for the flags: the experiment must be a three-robot one (the
// paper's set-up); an invalid window names its flag, other problems of the
// data the experiment.
std::shared_ptr<const MiluvTrial> LoadTrial(const std::string& root) {
  datasets::MiluvExperiment experiment = datasets::ReadMiluvExperiment(root, FLAGS_experiment);
  if (experiment.robots.size() != 3) {
    throw cli::UsageError{cli::Show("experiment", FLAGS_experiment) + ": has " +
                          std::to_string(experiment.robots.size()) +
                          " robots; the paper's experiment needs 3"};
  }
  MiluvTrialOptions options;
  options.start_s = FLAGS_start_s;
  options.duration_s = FLAGS_duration_s;
  options.comm_rate_hz = FLAGS_consensus_rate_hz;
  try {
    return std::make_shared<const MiluvTrial>(std::move(experiment), options);
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    for (const auto& [flag, value] :
         {std::pair{"start_s", FLAGS_start_s}, std::pair{"duration_s", FLAGS_duration_s}}) {
      if (message.find(std::string("MiluvTrialOptions.") + flag + ":") == 0) {
        throw cli::UsageError{cli::Show(flag, value) + message.substr(message.find(':'))};
      }
    }
    throw cli::UsageError{cli::Show("experiment", FLAGS_experiment) + ": " + message};
  }
}

int Main() {
  cli::RequirePositive("consensus_rate_hz", FLAGS_consensus_rate_hz);
  cli::RequirePositive("eval_rate_hz", FLAGS_eval_rate_hz);
  if (!(FLAGS_start_s >= 0.0)) {
    throw cli::UsageError{cli::Show("start_s", FLAGS_start_s) + ": must be >= 0"};
  }
  if (!(FLAGS_duration_s >= 0.0)) {
    throw cli::UsageError{cli::Show("duration_s", FLAGS_duration_s) + ": must be >= 0"};
  }
  if (FLAGS_threads < 0)
    throw cli::UsageError{cli::Show("threads", FLAGS_threads) + ": must be >= 0"};
  const std::vector<std::unique_ptr<Estimator>> estimators = cli::EstimatorsToRun("0.5", 1);
  const std::string output_dir =
      FLAGS_output_dir.empty() ? "results/miluv_" + FLAGS_experiment : FLAGS_output_dir;
  const std::string root =
      FLAGS_miluv_root.empty() ? WriteSyntheticExperiment(output_dir) : FLAGS_miluv_root;

  const std::shared_ptr<const MiluvTrial> trial = LoadTrial(root);
  for (const auto& [reason, count] : trial->dropped()) {
    cli::Messages() << "dclipse_miluv: left out " << count << " measurements: " << reason << "\n";
  }
  StudyOptions options;
  options.make_trial = [trial](int m) -> std::unique_ptr<Trial> {
    auto copy = std::make_unique<MiluvTrial>(*trial);
    copy->set_key({FLAGS_seed, m});
    return copy;
  };
  options.eval_times = trial->EvaluationTimes(FLAGS_eval_rate_hz);
  cli::WriteRobotStreamsIfAsked(
      "dclipse_miluv", [&] { return options.make_trial(0); }, options.eval_times);
  options.trials = 1;
  options.threads = FLAGS_threads;
  options.ranks = mpi::Ranks();  // its one trial runs on rank 0
  cli::Messages() << "dclipse_miluv: " << FLAGS_experiment << ", " << trial->duration_s()
                  << " s from " << FLAGS_start_s << " s, consensus at " << FLAGS_consensus_rate_hz
                  << " Hz, estimators " << FLAGS_estimators << "\n";
  // One trial: a line per estimator run instead of the trials' progress line.
  size_t runs = 0;
  if (FLAGS_progress) {
    options.on_run = [&](const std::string& name, int, double seconds) {
      cli::Messages() << "dclipse_miluv: [" << ++runs << "/" << estimators.size() << "] " << name
                      << " done in " << seconds << " s\n";
    };
  }
  const StudyResult result = RunStudy(options, estimators);

  RunInfo info;
  info.scenario = "miluv:" + FLAGS_experiment;
  info.num_robots = trial->num_robots();
  info.trials = 1;
  info.seed = FLAGS_seed;
  info.duration_s = trial->duration_s();
  return cli::Report("dclipse_miluv", result, info, output_dir);
}

}  // namespace
}  // namespace dclipse::experiments

int main(int argc, char** argv) {
  return dclipse::experiments::cli::Main(
      argc, argv, "dclipse_miluv", "the paper's experiment on a MILUV experiment; see README.md",
      dclipse::experiments::Main, [](const std::exception& e) {
        return dynamic_cast<const dclipse::datasets::MiluvError*>(&e) != nullptr;
      });
}
