// A Monte Carlo study on the 2D simulator: M trials of one scenario, every
// estimator run on the same data, and the paper's metrics (ARCHITECTURE.md,
// "Metrics") per (estimator, observer, target) over the SE(2) pose block,
// tangent [heading, x, y], error e = X_true (-) X_hat:
//   position aRMSE over e's (x, y) part, attitude aRMSE over its heading,
//   per-trial NEES over the whole block (n = 3),
//   W2 to the centralized estimate of the same target (when the study runs
//   the centralized EKF), time averaged per trial, then over trials.
// Trial 0 is also kept step by step for the time-series files.
#ifndef DCLIPSE_EXPERIMENTS_STUDY_H_
#define DCLIPSE_EXPERIMENTS_STUDY_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "datasets/sim2d.h"
#include "experiments/estimator.h"

namespace dclipse::experiments {

struct StudyOptions {
  datasets::Sim2dConfig config;
  int trials = 10;
  std::uint64_t seed = 1;
  int threads = 0;  // 0: all cores
  double eval_rate_hz = 50.0;
  std::ostream* progress = nullptr;  // progress line, if set
};

// One evaluation time of trial 0.
struct TimeseriesRow {
  double time = 0.0;
  Eigen::Vector3d error = Eigen::Vector3d::Zero();   // [heading, x, y]
  Eigen::Vector3d sigma3 = Eigen::Vector3d::Zero();  // 3 sqrt(diag(P))
  double nees = 0.0;                                 // e^T P^-1 e / 3
  std::optional<double> w2_mean;
  std::optional<double> w2_cov;
};

struct EstimateSummary {
  int observer = 0;
  int target = 0;
  double position_armse_m = 0.0;  // time average of aRMSE_k
  double attitude_armse_rad = 0.0;
  std::vector<double> position_armse_series;  // aRMSE_k
  std::vector<double> attitude_armse_series;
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
  int threads = 1;
};

// Runs the study. The estimators are shared by the worker threads (Run is
// const). Throws std::invalid_argument for an empty estimator list, a
// duplicated name or an invalid configuration, and rethrows the first
// failure of a trial.
StudyResult RunStudy(const StudyOptions& options,
                     const std::vector<std::unique_ptr<Estimator2d>>& estimators);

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
