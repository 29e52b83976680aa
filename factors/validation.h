// Construction-time checks shared by the factors. Each throws
// std::invalid_argument with a message "<factor>: <field> ..." naming the
// offending argument.
#ifndef DCLIPSE_FACTORS_VALIDATION_H_
#define DCLIPSE_FACTORS_VALIDATION_H_

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "factors/noise_model.h"
#include "lie/composite.h"
#include "lie/matrix_checks.h"

namespace dclipse::factors::internal {

// A vector or matrix: "<factor>: <field> has non-finite entries: entry ...".
using lie::RequireFinite;

// The names are views, made strings only for a message: measurement factors
// are built at every epoch, and a name longer than 15 characters, such as
// inter_robot_range, would cost a heap allocation per check.
inline void RequireFinite(double value, std::string_view factor, std::string_view field) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string(factor) + ": " + std::string(field) + " is not finite");
  }
}

inline void RequireDistinct(const lie::BlockKey& a, const lie::BlockKey& b, std::string_view factor,
                            std::string_view what) {
  if (a == b) {
    throw std::invalid_argument(std::string(factor) + ": " + std::string(what) +
                                " must be two different blocks, got " + lie::ToString(a) +
                                " twice");
  }
}

// A noise model of the given dimension from a covariance (NoiseModel checks
// it). Messages read "<factor>: covariance ...".
inline NoiseModel MakeNoise(const Eigen::MatrixXd& covariance, int dim, const std::string& factor) {
  return NoiseModel::FromCovariance(covariance, factor, dim);
}

}  // namespace dclipse::factors::internal

#endif  // DCLIPSE_FACTORS_VALIDATION_H_
