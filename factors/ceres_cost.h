// The one adapter from a Factor to a ceres::CostFunction over the lie
// manifolds. Parameter blocks are the factor's blocks in ambient storage; the
// residual is whitened by the factor's square-root information S, and the
// Jacobians are reported in the ambient space,
//     J_ambient_i = S * J_tangent_i * MinusJacobian_i(x_i),
// so that Ceres, multiplying by PlusJacobian_i(x_i), sees S * J_tangent_i.
#ifndef DCLIPSE_FACTORS_CERES_COST_H_
#define DCLIPSE_FACTORS_CERES_COST_H_

#include <memory>

#include <ceres/cost_function.h>

#include "factors/factor.h"

namespace dclipse::factors {

class FactorCostFunction final : public ceres::CostFunction {
 public:
  explicit FactorCostFunction(std::shared_ptr<const Factor> factor);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return EvaluateFactor(*factor_, parameters, residuals, jacobians);
  }
  // What Evaluate computes, for any factor: the whitened residual and the
  // ambient Jacobians (row-major, num_residuals x ambient size of each
  // block) of `factor`.
  static bool EvaluateFactor(const Factor& factor, double const* const* parameters,
                             double* residuals, double** jacobians);

  const Factor& factor() const { return *factor_; }

 private:
  std::shared_ptr<const Factor> factor_;
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_CERES_COST_H_
