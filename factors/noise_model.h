// A Gaussian noise model: covariance R and its square-root information
// S = L^-1 with R = L L^T, so that S r is white for r ~ N(0, R).
#ifndef DCLIPSE_FACTORS_NOISE_MODEL_H_
#define DCLIPSE_FACTORS_NOISE_MODEL_H_

#include <string>
#include <string_view>
#include <utility>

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

  NoiseModel(const NoiseModel&) = default;
  NoiseModel& operator=(const NoiseModel&) = default;
  // A move leaves its source the empty model (dim 0), whose views are empty.
  NoiseModel(NoiseModel&& other) noexcept : dim_(other.dim_), dense_(std::move(other.dense_)) {
    scalar_[0] = other.scalar_[0];
    scalar_[1] = other.scalar_[1];
    other.dim_ = 0;
  }
  NoiseModel& operator=(NoiseModel&& other) noexcept {
    dim_ = other.dim_;
    scalar_[0] = other.scalar_[0];
    scalar_[1] = other.scalar_[1];
    dense_ = std::move(other.dense_);
    if (this != &other) other.dim_ = 0;
    return *this;
  }

  int dim() const { return dim_; }
  // Views of the model's own storage, valid while it lives unchanged.
  Eigen::Map<const Eigen::MatrixXd> covariance() const { return {Data(), dim_, dim_}; }
  Eigen::Map<const Eigen::MatrixXd> sqrt_information() const {
    return {Data() + dim_ * dim_, dim_, dim_};
  }

  // S r, in place.
  void Whiten(double* residual) const;
  // S J, in place, for a row-major dim() x cols Jacobian.
  void WhitenJacobian(double* jacobian, int cols) const;

 private:
  NoiseModel() = default;
  NoiseModel(const Eigen::MatrixXd& covariance, const Eigen::MatrixXd& sqrt_information);

  // [vec(R); vec(S)]: a scalar model's two numbers inline (building one
  // allocates nothing), a larger model's in dense_.
  const double* Data() const { return dim_ == 1 ? scalar_ : dense_.data(); }

  int dim_ = 0;
  double scalar_[2] = {0.0, 0.0};
  Eigen::VectorXd dense_;  // empty when dim_ == 1
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_NOISE_MODEL_H_
