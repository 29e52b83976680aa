#include "factors/ceres_cost.h"

#include <vector>

#include "lie/ceres_manifold.h"

namespace dclipse::factors {

FactorCostFunction::FactorCostFunction(std::shared_ptr<const Factor> factor)
    : factor_(std::move(factor)) {
  set_num_residuals(factor_->num_residuals());
  for (const BlockSpec& block : factor_->blocks()) {
    mutable_parameter_block_sizes()->push_back(block.ambient_size);
  }
}

bool FactorCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const auto& blocks = factor_->blocks();
  const int m = factor_->num_residuals();
  std::vector<lie::RowMajorMatrix> tangent(blocks.size());
  std::vector<double*> tangent_ptrs(blocks.size(), nullptr);
  if (jacobians != nullptr) {
    for (size_t i = 0; i < blocks.size(); ++i) {
      if (jacobians[i] == nullptr) continue;
      tangent[i].resize(m, blocks[i].dof);
      tangent_ptrs[i] = tangent[i].data();
    }
  }
  if (!factor_->Evaluate(parameters, residuals, jacobians ? tangent_ptrs.data() : nullptr)) {
    return false;
  }
  factor_->noise().Whiten(residuals);
  if (jacobians == nullptr) return true;
  const Eigen::MatrixXd& s = factor_->noise().sqrt_information();
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (jacobians[i] == nullptr) continue;
    Eigen::Map<lie::RowMajorMatrix> ambient(jacobians[i], m, blocks[i].ambient_size);
    ambient = s * tangent[i] * lie::MinusJacobian(blocks[i].kind, parameters[i], blocks[i].dof);
  }
  return true;
}

}  // namespace dclipse::factors
