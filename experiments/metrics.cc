#include "experiments/metrics.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace dclipse::experiments {

double MahalanobisSquared(const Eigen::VectorXd& e, const Eigen::MatrixXd& sigma) {
  if (sigma.rows() != e.size() || sigma.cols() != e.size()) {
    throw std::invalid_argument("MahalanobisSquared: error of size " + std::to_string(e.size()) +
                                " with a " + std::to_string(sigma.rows()) + "x" +
                                std::to_string(sigma.cols()) + " covariance");
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(sigma);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("MahalanobisSquared: covariance is not positive definite");
  }
  return llt.matrixL().solve(e).squaredNorm();
}

Eigen::MatrixXd SqrtPsd(const Eigen::MatrixXd& a) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (a + a.transpose()));
  const Eigen::VectorXd roots = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * roots.asDiagonal() * eig.eigenvectors().transpose();
}

double Bures(const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y) {
  const Eigen::MatrixXd root_y = SqrtPsd(sigma_y);
  const Eigen::MatrixXd cross = SqrtPsd(root_y * sigma_x * root_y);
  const double squared = sigma_x.trace() + sigma_y.trace() - 2.0 * cross.trace();
  return std::sqrt(std::max(0.0, squared));
}

double Wasserstein2Parts::Total() const { return std::hypot(mean, covariance); }

Wasserstein2Parts Wasserstein2(const Eigen::VectorXd& mean_difference,
                               const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y) {
  return {mean_difference.norm(), Bures(sigma_x, sigma_y)};
}

void ArmseAccumulator::Add(int step, const Eigen::VectorXd& error) {
  if (step < 0 || step >= num_steps()) {
    throw std::out_of_range("ArmseAccumulator: step " + std::to_string(step) + " of " +
                            std::to_string(num_steps()));
  }
  sum_[static_cast<size_t>(step)] += error.squaredNorm() / static_cast<double>(error.size());
  ++count_[static_cast<size_t>(step)];
}

double ArmseAccumulator::Armse(int step) const {
  const size_t k = static_cast<size_t>(step);
  if (count_[k] == 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(sum_[k] / count_[k]);
}

std::vector<double> ArmseAccumulator::Series() const {
  std::vector<double> series(sum_.size());
  for (int k = 0; k < num_steps(); ++k) series[static_cast<size_t>(k)] = Armse(k);
  return series;
}

double ArmseAccumulator::TimeAverage() const {
  double total = 0.0;
  int n = 0;
  for (int k = 0; k < num_steps(); ++k) {
    if (count_[static_cast<size_t>(k)] == 0) continue;
    total += Armse(k);
    ++n;
  }
  return n == 0 ? std::numeric_limits<double>::quiet_NaN() : total / n;
}

void NeesAccumulator::Add(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance) {
  if (steps_ > 0 && error.size() != dim_) {
    throw std::invalid_argument("NeesAccumulator: error dimension changed");
  }
  dim_ = static_cast<int>(error.size());
  sum_ += MahalanobisSquared(error, covariance);
  ++steps_;
}

double NeesAccumulator::Nees() const {
  if (steps_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return sum_ / (static_cast<double>(steps_) * dim_);
}

}  // namespace dclipse::experiments
