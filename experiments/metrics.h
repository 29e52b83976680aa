// The paper's evaluation metrics (ARCHITECTURE.md, "Metrics"), computed from
// errors e = X_true (-) X_hat of one state block:
//   aRMSE_k   = sqrt( (1/M) sum_m (1/n) e_mk^T e_mk )  per component,
//   aRMSE-bar = (1/(K+1)) sum_k aRMSE_k,
//   NEES      = (1/((K+1) n)) sum_k e_k^T Sigma_k^-1 e_k  per trial,
//   W2^2      = |mu_x (-) mu_y|^2 + Bures(Sigma_x, Sigma_y)^2, with
//   Bures^2   = tr(Sx + Sy - 2 (Sy^1/2 Sx Sy^1/2)^1/2).
#ifndef DCLIPSE_EXPERIMENTS_METRICS_H_
#define DCLIPSE_EXPERIMENTS_METRICS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "lie/composite.h"

namespace dclipse::experiments {

// Where a pose block's tangent holds each physical part (ARCHITECTURE.md,
// "Tangent ordering"): SE2 [phi, x, y], SE3 [phi; r], SE23 [phi; v; r].
struct TangentPart {
  int offset = 0;
  int size = 0;  // 0: the pose has no such part
};
struct PoseComponents {
  std::string group;  // "SE2", "SE3", "SE23"
  TangentPart attitude;
  TangentPart velocity;
  TangentPart position;
  // One name and unit per tangent entry, for result files: "heading" "rad",
  // "x" "m", ...
  std::vector<std::string> names;
  std::vector<std::string> units;
};
// Throws std::invalid_argument for a group that is not a pose (SE2, SE3, SE23).
const PoseComponents& ComponentsOf(lie::GroupKind kind);

// e = X_true (-) X_hat of one pose block; throws std::invalid_argument if the
// two are of different groups.
Eigen::VectorXd PoseError(const lie::BlockValue& truth, const lie::BlockValue& estimate);
// |X (-) Y|, PoseError(x, y).norm() to the bit, without a heap allocation (the
// study takes it per estimate and evaluation time, for W2's mean part).
double PoseDistance(const lie::BlockValue& x, const lie::BlockValue& y);

// e^T Sigma^-1 e by a Cholesky solve; throws std::invalid_argument if Sigma
// is not positive definite or the sizes differ. Up to a pose's 9 x 9 without
// a heap allocation, to the bits of a solve on a heap copy.
double MahalanobisSquared(const Eigen::VectorXd& e, const Eigen::MatrixXd& sigma);

// The principal square root of a symmetric positive semi-definite matrix.
Eigen::MatrixXd SqrtPsd(const Eigen::MatrixXd& a);

// The Bures metric between two covariances (>= 0; clamps rounding below 0);
// with root_y = SqrtPsd(sigma_y) given (a reference that several estimates
// are measured against), the same number.
double Bures(const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y);
double Bures(const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y,
             const Eigen::MatrixXd& root_y);

// The two parts of the 2-Wasserstein distance between N(mu_x, Sx) and
// N(mu_y, Sy) of one pose block, with root_y = SqrtPsd(Sy) (a reference that
// several estimates are measured against takes its root once). Throws
// std::invalid_argument if the means are of different groups.
struct Wasserstein2Parts {
  double mean = 0.0;        // |mu_x (-) mu_y| (PoseDistance)
  double covariance = 0.0;  // Bures(Sx, Sy)
  double Total() const;     // sqrt(mean^2 + covariance^2)
};
Wasserstein2Parts Wasserstein2(const lie::BlockValue& mu_x, const lie::BlockValue& mu_y,
                               const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y,
                               const Eigen::MatrixXd& root_y);

// Accumulates one component's squared errors over trials, per time step:
// Add(k, e) for each trial's error at step k; Armse(k) and the time average.
class ArmseAccumulator {
 public:
  explicit ArmseAccumulator(int num_steps) : sum_(num_steps, 0.0), count_(num_steps, 0) {}
  // `error` may be a segment of a pose's error (it is read in place).
  void Add(int step, Eigen::Ref<const Eigen::VectorXd> error);
  int num_steps() const { return static_cast<int>(sum_.size()); }
  // sqrt(mean over trials of e^T e / n) at step k; NaN if nothing was added.
  double Armse(int step) const;
  std::vector<double> Series() const;
  // Mean of Armse(k) over the steps that have data.
  double TimeAverage() const;

 private:
  std::vector<double> sum_;  // sum over trials of e^T e / n
  std::vector<int> count_;
};

// Accumulates one trial's NEES: Add(e, Sigma) per step, Nees() at the end.
class NeesAccumulator {
 public:
  // Returns the step's e^T Sigma^-1 e (MahalanobisSquared).
  double Add(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance);
  int num_steps() const { return steps_; }
  double Nees() const;  // (1/((K+1) n)) sum e^T Sigma^-1 e; NaN if empty

 private:
  double sum_ = 0.0;
  int steps_ = 0;
  int dim_ = 0;
};

}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_METRICS_H_
