// Construction-time checks shared by the factors. Each throws
// std::invalid_argument with a message "<factor>: <field> ..." naming the
// offending argument.
#ifndef DCLIPSE_FACTORS_VALIDATION_H_
#define DCLIPSE_FACTORS_VALIDATION_H_

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "factors/noise_model.h"
#include "lie/composite.h"

namespace dclipse::factors::internal {

template <class Derived>
void RequireFinite(const Eigen::MatrixBase<Derived>& value, const std::string& factor,
                   const std::string& field) {
  if (!value.allFinite()) {
    throw std::invalid_argument(factor + ": " + field + " has non-finite entries");
  }
}

inline void RequireFinite(double value, const std::string& factor, const std::string& field) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(factor + ": " + field + " is not finite");
  }
}

inline void RequireDistinct(const lie::BlockKey& a, const lie::BlockKey& b,
                            const std::string& factor, const std::string& what) {
  if (a == b) {
    throw std::invalid_argument(factor + ": " + what + " must be two different blocks, got " +
                                lie::ToString(a) + " twice");
  }
}

// A noise model of the given dimension from a covariance (NoiseModel checks
// symmetry, finiteness and positive definiteness).
// Messages read "<factor>: covariance ...".
inline NoiseModel MakeNoise(const Eigen::MatrixXd& covariance, int dim, const std::string& factor) {
  if (covariance.rows() != dim || covariance.cols() != dim) {
    throw std::invalid_argument(factor + ": covariance must be " + std::to_string(dim) + "x" +
                                std::to_string(dim) + ", got " + std::to_string(covariance.rows()) +
                                "x" + std::to_string(covariance.cols()));
  }
  return NoiseModel::FromCovariance(covariance, factor);
}

// A scalar noise model from a variance; messages read
// "<factor>: variance: covariance ...".
inline NoiseModel MakeScalarNoise(double variance, const std::string& factor) {
  return NoiseModel::FromCovariance(Eigen::MatrixXd::Constant(1, 1, variance),
                                    factor + ": variance");
}

}  // namespace dclipse::factors::internal

#endif  // DCLIPSE_FACTORS_VALIDATION_H_
