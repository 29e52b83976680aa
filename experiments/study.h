// A Monte Carlo study: M trials of one scenario (any data source, through
// experiments/trial.h), every estimator run on the same data, and the
// paper's metrics (ARCHITECTURE.md, "Metrics") per (estimator, observer,
// target) over the target's pose block (SE2 [heading, x, y] or SE23
// [phi; v; r]), error e = X_true (-) X_hat:
//   position, attitude and (SE23) velocity aRMSE over e's parts
//   (experiments/metrics.h, PoseComponents),
//   per-trial NEES over the whole pose block,
//   W2 to the centralized estimate of the same target (when the study runs
//   the centralized EKF), time averaged per trial, then over trials.
// Trial 0 is also kept step by step for the time-series files.
#ifndef DCLIPSE_EXPERIMENTS_STUDY_H_
#define DCLIPSE_EXPERIMENTS_STUDY_H_

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "experiments/estimator.h"
#include "experiments/monte_carlo.h"
#include "experiments/trial.h"
#include "experiments/trial_result.h"

namespace dclipse::experiments {

struct StudyOptions {
  // Trial m of the study; its data must depend on m only (and the seed the
  // function holds), so that results do not depend on the thread count.
  std::function<std::unique_ptr<Trial>(int)> make_trial;
  std::vector<double> eval_times;  // times of every trial's truth (EvaluationTimes)
  int trials = 10;
  int threads = 0;                   // 0: all cores
  std::ostream* progress = nullptr;  // progress line, if set
  // If set, called after each estimator's run of a trial with the
  // estimator's name, the trial and the run's wall time (s), one call at a
  // time (from the worker threads): progress within a long trial.
  std::function<void(const std::string&, int, double)> on_run;
  // The processes of an MPI job that share the trials (trial m on rank
  // m % size, each on `threads` threads; experiments/mpi_trials.h): rank 0
  // reduces every trial, in trial order, and prints the progress line; the
  // others send it their trials' results. nullptr: this process runs them
  // all.
  TrialRanks* ranks = nullptr;
};

struct EstimateSummary {
  int observer = 0;
  int target = 0;
  lie::GroupKind pose_kind = lie::GroupKind::kSE2;
  double position_armse_m = 0.0;  // time average of aRMSE_k
  double attitude_armse_rad = 0.0;
  std::optional<double> velocity_armse_mps;   // poses with a velocity (SE23)
  std::vector<double> position_armse_series;  // aRMSE_k
  std::vector<double> attitude_armse_series;
  std::vector<double> velocity_armse_series;
  double nees = 0.0;  // mean over trials
  std::vector<double> nees_trials;
  std::optional<double> w2_mean;  // mean over trials of the time-averaged W2 parts
  std::optional<double> w2_cov;
  std::vector<TimeseriesRow> trial0;
};

struct EstimatorSummary {
  std::string name;
  std::string kind;
  bool communicates = false;
  double wall_time_s = 0.0;  // summed over trials (thread time)
  CommunicationTotals communication;
  std::map<std::string, long> rejected;
  std::vector<EstimateSummary> estimates;
};

struct StudyResult {
  std::vector<double> eval_times;
  std::vector<EstimatorSummary> estimators;  // in the order given
  double wall_time_s = 0.0;
  int threads = 1;  // per process
  int ranks = 1;    // processes of an MPI job
  // False on the ranks other than 0 of an MPI job: they ran their share of
  // the trials and hold no results.
  bool reduced = true;
};

// Runs the study. The estimators are shared by the worker threads (Run is
// const). Throws std::invalid_argument for an empty estimator list, a
// duplicated name, no trial function, trials < 1 or no evaluation time, and
// rethrows the first failure of a trial.
StudyResult RunStudy(const StudyOptions& options,
                     const std::vector<std::unique_ptr<Estimator>>& estimators);

// The summary of the estimator named `name`; throws std::invalid_argument if
// the study did not run it.
const EstimatorSummary& FindEstimator(const StudyResult& result, const std::string& name);

// The centralized EKF and batch side by side per robot ("batch vs filter"),
// when both ran.
struct BatchVsFilterRow {
  int robot = 0;
  const EstimateSummary* centralized = nullptr;
  const EstimateSummary* batch = nullptr;
};
std::vector<BatchVsFilterRow> BatchVsFilter(const StudyResult& result);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_STUDY_H_
