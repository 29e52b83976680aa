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
#include "lie/matrix_checks.h"

namespace dclipse::factors::internal {

// A vector or matrix: "<factor>: <field> has non-finite entries: entry ...".
using lie::RequireFinite;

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
// it). Messages read "<factor>: covariance ...".
inline NoiseModel MakeNoise(const Eigen::MatrixXd& covariance, int dim, const std::string& factor) {
  return NoiseModel::FromCovariance(covariance, factor, dim);
}

}  // namespace dclipse::factors::internal

#endif  // DCLIPSE_FACTORS_VALIDATION_H_
