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

namespace {

// Evaluate's buffers, kept per thread (Ceres may evaluate residual blocks on
// several) and reused, so that an evaluation does not allocate once they
// have grown to the largest factor's sizes.
struct Scratch {
  std::vector<double> tangent;  // each block's m x dof_i tangent Jacobian, in turn
  std::vector<double*> tangent_ptrs;
  std::vector<double> whitened;  // S J_tangent of one block
  std::vector<double> minus;     // one block's MinusJacobian
};
thread_local Scratch scratch;

}  // namespace

bool FactorCostFunction::EvaluateFactor(const Factor& factor, double const* const* parameters,
                                        double* residuals, double** jacobians) {
  const auto& blocks = factor.blocks();
  const int m = factor.num_residuals();
  Scratch& s = scratch;
  s.tangent_ptrs.assign(blocks.size(), nullptr);
  if (jacobians != nullptr) {
    size_t size = 0;
    for (size_t i = 0; i < blocks.size(); ++i) {
      if (jacobians[i] != nullptr) size += static_cast<size_t>(m) * blocks[i].dof;
    }
    if (s.tangent.size() < size) s.tangent.resize(size);
    for (size_t i = 0, offset = 0; i < blocks.size(); ++i) {
      if (jacobians[i] == nullptr) continue;
      s.tangent_ptrs[i] = s.tangent.data() + offset;
      offset += static_cast<size_t>(m) * blocks[i].dof;
    }
  }
  if (!factor.Evaluate(parameters, residuals, jacobians ? s.tangent_ptrs.data() : nullptr)) {
    return false;
  }
  factor.noise().Whiten(residuals);
  if (jacobians == nullptr) return true;
  const Eigen::Map<const Eigen::MatrixXd> sqrt_information = factor.noise().sqrt_information();
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (jacobians[i] == nullptr) continue;
    const int dof = blocks[i].dof;
    const int ambient_size = blocks[i].ambient_size;
    if (s.whitened.size() < static_cast<size_t>(m) * dof) s.whitened.resize(m * dof);
    if (s.minus.size() < static_cast<size_t>(dof) * ambient_size)
      s.minus.resize(dof * ambient_size);
    // Column-major, as the temporary of Eigen's S * J_tangent * MinusJacobian
    // in one expression, so that the rounding is that expression's.
    Eigen::Map<Eigen::MatrixXd> whitened(s.whitened.data(), m, dof);
    whitened.noalias() =
        sqrt_information * Eigen::Map<const lie::RowMajorMatrix>(s.tangent_ptrs[i], m, dof);
    lie::MinusJacobian(blocks[i].kind, parameters[i], dof, s.minus.data());
    Eigen::Map<lie::RowMajorMatrix>(jacobians[i], m, ambient_size).noalias() =
        whitened * Eigen::Map<const lie::RowMajorMatrix>(s.minus.data(), dof, ambient_size);
  }
  return true;
}

}  // namespace dclipse::factors
