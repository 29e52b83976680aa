// The centralized baselines on the 2D simulator (observer 0, every target):
//
// - CentralizedEkf: one filters::Ekf over all robots' poses with every
//   measurement (each inter-robot range once, every GPS fix), propagated
//   with every robot's odometry.
// - CentralizedBatch: the MAP estimate of all trajectories at once
//   (filters::BatchEstimator): one variable per robot per key frame (every
//   measurement time and every evaluation time), odometry preintegrated
//   between key frames into RelativeMotion factors, the same range and GPS
//   factors as the EKF, anchored by the shared initial belief as a prior on
//   each robot's first pose. It is initialized by dead reckoning from that
//   belief and reports the marginal covariances of its solution.
#ifndef DCLIPSE_EXPERIMENTS_CENTRALIZED_H_
#define DCLIPSE_EXPERIMENTS_CENTRALIZED_H_

#include <string>
#include <vector>

#include "experiments/estimator.h"
#include "filters/batch.h"
#include "filters/ekf.h"

namespace dclipse::experiments {

class CentralizedEkf final : public Estimator {
 public:
  explicit CentralizedEkf(filters::EkfOptions options = {}) : options_(std::move(options)) {}
  std::string name() const override { return "centralized"; }
  std::string kind() const override { return "centralized"; }
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

 private:
  filters::EkfOptions options_;
};

class CentralizedBatch final : public Estimator {
 public:
  explicit CentralizedBatch(filters::BatchOptions options = {}) : options_(options) {}
  std::string name() const override { return "batch"; }
  std::string kind() const override { return "batch"; }
  // Throws std::runtime_error if the solver does not return a usable
  // solution with covariances.
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

 private:
  filters::BatchOptions options_;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_CENTRALIZED_H_
