// A Gaussian noise model: covariance R and its square-root information
// S = L^-1 with R = L L^T, so that S r is white for r ~ N(0, R).
#ifndef DCLIPSE_FACTORS_NOISE_MODEL_H_
#define DCLIPSE_FACTORS_NOISE_MODEL_H_

#include <string>
#include <string_view>

#include <Eigen/Core>

#include "lie/matrix_checks.h"

namespace dclipse::factors {

class NoiseModel {
 public:
  // Throws std::invalid_argument "<what>: covariance ..." unless the
  // covariance is a finite, symmetric positive definite matrix of dimension
  // `dim` (any square size >= 1 by default), lie::RequireCovariance. Stores
  // (R + R^T) / 2.
  static NoiseModel FromCovariance(const Eigen::MatrixXd& covariance,
                                   const std::string& what = "noise covariance",
                                   Eigen::Index dim = lie::kAnyNonEmptySize);

  // The scalar model N(0, variance): FromCovariance of the 1x1 matrix
  // [variance], to the bit, with the same error for a variance that is not
  // finite and positive ("<what>: covariance ..."). Its checks and its square
  // root are written for one number: measurements of every epoch build one
  // (an S1 trial with 17 robots, 816,000 ranges), and the general checks'
  // Cholesky factorizations and messages took 13% of a filter's run.
  static NoiseModel FromVariance(double variance, std::string_view what);

  int dim() const { return static_cast<int>(covariance_.rows()); }
  const Eigen::MatrixXd& covariance() const { return covariance_; }
  const Eigen::MatrixXd& sqrt_information() const { return sqrt_information_; }

  // S r, in place.
  void Whiten(double* residual) const;
  // S J, in place, for a row-major dim() x cols Jacobian.
  void WhitenJacobian(double* jacobian, int cols) const;

 private:
  NoiseModel(Eigen::MatrixXd covariance, Eigen::MatrixXd sqrt_information)
      : covariance_(std::move(covariance)), sqrt_information_(std::move(sqrt_information)) {}

  Eigen::MatrixXd covariance_;
  Eigen::MatrixXd sqrt_information_;
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_NOISE_MODEL_H_
