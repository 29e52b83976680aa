#include "factors/prior.h"

#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "factors/jacobian.h"
#include "factors/validation.h"
#include "lie/matrix_checks.h"

namespace dclipse::factors {

namespace {

void CheckMean(const lie::CompositeState& mean) {
  if (mean.NumBlocks() == 0) throw std::invalid_argument("prior: mean has no blocks");
  for (const lie::CompositeState::Block& block : mean.blocks()) {
    const Eigen::Map<const Eigen::VectorXd> entries(lie::AmbientData(block.value),
                                                    lie::AmbientSize(block.value));
    internal::RequireFinite(entries, "prior", "mean block " + lie::ToString(block.key));
  }
}

// The factor's blocks, one per block of the mean. The mean is checked here and
// in PriorNoise, whichever the compiler evaluates first.
BlockSpecs BlocksOf(const lie::CompositeState& mean) {
  CheckMean(mean);
  BlockSpecs blocks;
  for (const lie::CompositeState::Block& block : mean.blocks()) {
    blocks.push_back(
        {block.key, lie::KindOf(block.value), lie::AmbientSize(block.value), block.dim});
  }
  return blocks;
}

NoiseModel PriorNoise(const lie::CompositeState& mean, const Eigen::MatrixXd& covariance) {
  CheckMean(mean);
  return internal::MakeNoise(covariance, mean.Dim(), "prior");
}

}  // namespace

Prior::Prior(lie::CompositeState mean, const Eigen::MatrixXd& covariance)
    : CopyableFactor(BlocksOf(mean), PriorNoise(mean, covariance)), mean_(std::move(mean)) {}

bool Prior::Evaluate(double const* const* parameters, double* residual, double** jacobians) const {
  const int m = num_residuals();
  Eigen::Map<Eigen::VectorXd> r(residual, m);
  const std::vector<lie::CompositeState::Block>& blocks = mean_.blocks();
  for (size_t i = 0; i < blocks.size(); ++i) {
    const lie::CompositeState::Block& block = blocks[i];
    double* jacobian = jacobians != nullptr ? jacobians[i] : nullptr;
    std::visit(
        [&](const auto& value) {
          using G = typename std::decay_t<decltype(value)>::Group;
          if constexpr (G::kDof == Eigen::Dynamic) {
            const Eigen::Map<const Eigen::VectorXd> x(parameters[i], block.dim);
            r.segment(block.offset, block.dim) = x - value.element;
            if (jacobian != nullptr) {
              auto j = MapJacobian(jacobian, m, block.dim);
              j.setZero();
              j.middleRows(block.offset, block.dim).setIdentity();
            }
          } else {
            const typename G::Element x = Eigen::Map<const typename G::Element>(parameters[i]);
            const typename G::Tangent e = G::Minus(x, value.element);
            r.template segment<G::kDof>(block.offset) = e;
            if (jacobian != nullptr) {
              auto j = MapJacobian(jacobian, m, G::kDof);
              j.setZero();
              j.template middleRows<G::kDof>(block.offset) = G::JrInv(e);
            }
          }
        },
        block.value);
  }
  return lie::AllFinite(r);
}

LinearizedPrior::LinearizedPrior(lie::CompositeState linearization_point, Eigen::MatrixXd a,
                                 Eigen::VectorXd r0)
    : CopyableFactor(BlocksOf(linearization_point),
                     NoiseModel::FromCovariance(Eigen::MatrixXd::Identity(r0.size(), r0.size()),
                                                "linearized_prior", static_cast<int>(r0.size()))),
      deviation_(linearization_point,
                 Eigen::MatrixXd::Identity(linearization_point.Dim(), linearization_point.Dim())),
      a_(std::move(a)),
      r0_(std::move(r0)) {
  if (a_.cols() != linearization_point.Dim() || a_.rows() != r0_.size()) {
    throw std::invalid_argument("linearized_prior: A is " + std::to_string(a_.rows()) + "x" +
                                std::to_string(a_.cols()) + ", expected " +
                                std::to_string(r0_.size()) + "x" +
                                std::to_string(linearization_point.Dim()));
  }
  internal::RequireFinite(a_, "linearized_prior", "A");
  internal::RequireFinite(r0_, "linearized_prior", "r_0");
}

bool LinearizedPrior::Evaluate(double const* const* parameters, double* residual,
                               double** jacobians) const {
  // X (-) X_bar: the unwhitened residual of a Prior at X_bar.
  thread_local Eigen::VectorXd delta;
  delta.resize(a_.cols());
  if (!deviation_.Evaluate(parameters, delta.data(), nullptr)) return false;
  Eigen::Map<Eigen::VectorXd> r(residual, r0_.size());
  r = r0_ + a_ * delta;
  for (size_t i = 0, offset = 0; jacobians != nullptr && i < blocks().size(); ++i) {
    const int dof = blocks()[i].dof;
    if (jacobians[i] != nullptr) {
      MapJacobian(jacobians[i], static_cast<int>(r0_.size()), dof) =
          a_.middleCols(static_cast<Eigen::Index>(offset), dof);
    }
    offset += static_cast<size_t>(dof);
  }
  return lie::AllFinite(r);
}

}  // namespace dclipse::factors
