// What the experiment binaries (dclipse_sim, dclipse_miluv) share: the
// flags that choose and tune the estimators and where results go, the
// estimators by name, the report (result files, table, figures), and the
// exit-status convention: 0 done, 2 a bad flag value or bad input data (the
// message names the flag and its value, or the file, line and column), 1
// anything else.
//
// Flags (defined here, so every binary has them with one meaning):
//   --estimators, --omega, --passive_fusion, --passive_omega,
//   --gate_probability, --batch_gate_probability,
//   --batch_initializer_period_s, --batch_memory_gib,
//   --threads, --output_dir, --plot, --progress, --seed.
#ifndef DCLIPSE_EXPERIMENTS_CLI_H_
#define DCLIPSE_EXPERIMENTS_CLI_H_

#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gflags/gflags.h>

#include "experiments/estimator.h"
#include "experiments/results.h"
#include "experiments/study.h"
#include "experiments/trial.h"

DECLARE_string(estimators);
DECLARE_string(omega);
DECLARE_double(gate_probability);
DECLARE_double(batch_gate_probability);
DECLARE_double(message_deadline_s);
DECLARE_double(rmi_loss_probability);
DECLARE_double(consensus_loss_probability);
DECLARE_int32(threads);
DECLARE_double(batch_memory_gib);
DECLARE_string(output_dir);
DECLARE_bool(plot);
DECLARE_bool(progress);
DECLARE_uint64(seed);

namespace dclipse::experiments::cli {

// A bad flag value or bad input data: exit status 2.
struct UsageError {
  std::string message;
};

// "--flag=value".
template <class T>
std::string Show(const std::string& flag, const T& value) {
  std::ostringstream out;
  out << "--" << flag << "=" << value;
  return out.str();
}

// Throws UsageError unless value is finite and > 0.
void RequirePositive(const std::string& flag, double value);

// The estimators of --estimators, the proposed ones with the CI weight
// `omega` (--omega if set, else the caller's default); throws UsageError
// naming the flag for an unknown, repeated or empty entry or a bad weight.
std::vector<std::unique_ptr<Estimator>> MakeEstimators(const std::string& default_omega);

// Runs the study with --threads and --progress, over the ranks of the MPI
// job if the binary runs under mpirun (experiments/mpi_trials.h; --threads=0
// then shares this host's cores among its ranks); throws UsageError before it
// starts if the batch is asked for and its trials at a time need more memory
// than --batch_memory_gib or the system has available.
// --write_robot_streams: trial 0's robot streams and the evaluation times
// into that directory (rank 0 only under MPI); throws UsageError naming the
// flag if they cannot be written.
void WriteRobotStreamsIfAsked(const std::string& program,
                              const std::function<std::unique_ptr<Trial>()>& trial_zero,
                              const std::vector<double>& eval_times);

// The estimators a study runs: MakeEstimators', or, with --robot_estimates,
// the robot processes' estimates of trial 0 as the one distributed
// estimator --estimators names (experiments::RobotProcessesEstimator);
// throws UsageError unless then `trials` is 1 and the list names files.
std::vector<std::unique_ptr<Estimator>> EstimatorsToRun(const std::string& default_omega,
                                                        int trials);

StudyResult Run(StudyOptions options, const std::vector<std::unique_ptr<Estimator>>& estimators);

// Writes the result files into `output_dir` (RunInfo.flags: every flag of
// `program`'s own file, of this one and of sim2d_flags.h), prints the table and, with --plot,
// draws the figures. Returns the exit status (1 if plotting failed). Does
// nothing on an MPI rank other than 0 (the result is not `reduced` there).
int Report(const std::string& program, const StudyResult& result, RunInfo info,
           const std::string& output_dir);

// Where a binary's messages go: std::cerr, or nowhere on an MPI rank other
// than 0, so that a job prints each message once.
std::ostream& Messages();

// Parses the flags, starts MPI if an MPI launcher started the binary
// (experiments/mpi_trials.h), runs `main` and maps what it throws to the
// exit status (UsageError and `usage_errors` to 2 with "<program>:
// <message>", anything else to 1 with "<program>: error: <message>"). Under
// MPI a rank that fails prints its rank before the message and ends the
// whole job (MPI_Abort) with that status, so that no rank waits for it.
int Main(int argc, char** argv, const std::string& program, const std::string& usage,
         const std::function<int()>& main,
         const std::function<bool(const std::exception&)>& is_usage_error = nullptr);

}  // namespace dclipse::experiments::cli

#endif  // DCLIPSE_EXPERIMENTS_CLI_H_
