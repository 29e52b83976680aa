// What one trial of a Monte Carlo study contributes to its summary, per
// estimator: the errors and NEES of every (observer, target) estimate, its
// W2 to the centralized estimate, the communication totals and rejections,
// and trial 0's time series (experiments/study.cc reduces these in trial
// order). And its exact encoding, by which a trial run by another process of
// an MPI job (experiments/mpi_trials.h) reaches the one that reduces:
// doubles by their bits (consensus/wire.h), so that the reduction gives the
// same bits as in one process.
#ifndef DCLIPSE_EXPERIMENTS_TRIAL_RESULT_H_
#define DCLIPSE_EXPERIMENTS_TRIAL_RESULT_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "experiments/estimator.h"
#include "lie/composite.h"

namespace dclipse::experiments {

// One evaluation time of trial 0.
struct TimeseriesRow {
  double time = 0.0;
  Eigen::VectorXd error;   // e in the pose's tangent
  Eigen::VectorXd sigma3;  // 3 sqrt(diag(P))
  double nees = 0.0;       // e^T P^-1 e / n
  std::optional<double> w2_mean;
  std::optional<double> w2_cov;
};

// What one trial contributes to one (estimator, observer, target).
struct EstimateTrial {
  int observer = 0;
  int target = 0;
  lie::GroupKind pose_kind = lie::GroupKind::kSE2;
  std::vector<Eigen::VectorXd> errors;  // per evaluation time
  double nees = 0.0;
  std::optional<double> w2_mean;  // time averages
  std::optional<double> w2_cov;
  std::vector<TimeseriesRow> rows;  // trial 0 only
};

struct EstimatorTrial {
  double wall_time_s = 0.0;
  CommunicationTotals communication;
  std::map<std::string, long> rejected;
  std::vector<EstimateTrial> estimates;  // in the order of the estimator's beliefs
};

// One entry per estimator of the study, in its order.
using TrialResult = std::vector<EstimatorTrial>;

// Trial `trial`'s result as bytes: the trial index, then every field, doubles
// by their bits.
std::vector<std::uint8_t> EncodeTrial(int trial, const TrialResult& result);

// The trial index and result of EncodeTrial's bytes, bit for bit; throws
// std::invalid_argument naming the field for truncated input, trailing bytes
// or a pose kind that is not a pose.
std::pair<int, TrialResult> DecodeTrial(const std::vector<std::uint8_t>& bytes);

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_TRIAL_RESULT_H_
