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
std::vector<BlockSpec> BlocksOf(const lie::CompositeState& mean) {
  CheckMean(mean);
  std::vector<BlockSpec> blocks;
  blocks.reserve(static_cast<size_t>(mean.NumBlocks()));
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

// X (-) X_bar blockwise into `delta` (dim entries) and, if `jr_inv` is
// set, each block's JrInv(X_i (-) X_bar_i) (dof_i x dof_i; the identity for
// a vector block) into (*jr_inv)[i].
void Deviation(const lie::CompositeState& mean, double const* const* parameters,
               Eigen::VectorXd& delta, std::vector<Eigen::MatrixXd>* jr_inv) {
  const std::vector<lie::CompositeState::Block>& blocks = mean.blocks();
  for (size_t i = 0; i < blocks.size(); ++i) {
    const lie::CompositeState::Block& block = blocks[i];
    std::visit(
        [&](const auto& value) {
          using G = typename std::decay_t<decltype(value)>::Group;
          if constexpr (G::kDof == Eigen::Dynamic) {
            const Eigen::Map<const Eigen::VectorXd> x(parameters[i], block.dim);
            delta.segment(block.offset, block.dim) = x - value.element;
            if (jr_inv != nullptr) (*jr_inv)[i] = Eigen::MatrixXd::Identity(block.dim, block.dim);
          } else {
            const typename G::Element x = Eigen::Map<const typename G::Element>(parameters[i]);
            const typename G::Tangent e = G::Minus(x, value.element);
            delta.template segment<G::kDof>(block.offset) = e;
            if (jr_inv != nullptr) (*jr_inv)[i] = G::JrInv(e);
          }
        },
        block.value);
  }
}

}  // namespace

Prior::Prior(lie::CompositeState mean, const Eigen::MatrixXd& covariance)
    : CopyableFactor(BlocksOf(mean), PriorNoise(mean, covariance)), mean_(std::move(mean)) {}

bool Prior::Evaluate(double const* const* parameters, double* residual, double** jacobians) const {
  const int m = num_residuals();
  Eigen::Map<Eigen::VectorXd> r(residual, m);
  thread_local Eigen::VectorXd delta;
  thread_local std::vector<Eigen::MatrixXd> jr_inv;
  delta.resize(m);
  jr_inv.resize(mean_.blocks().size());
  Deviation(mean_, parameters, delta, jacobians != nullptr ? &jr_inv : nullptr);
  r = delta;
  for (size_t i = 0; jacobians != nullptr && i < mean_.blocks().size(); ++i) {
    if (jacobians[i] == nullptr) continue;
    const lie::CompositeState::Block& block = mean_.blocks()[i];
    auto j = MapJacobian(jacobians[i], m, block.dim);
    j.setZero();
    j.middleRows(block.offset, block.dim) = jr_inv[i];
  }
  return lie::AllFinite(r);
}

LinearizedPrior::LinearizedPrior(lie::CompositeState linearization_point, Eigen::MatrixXd a,
                                 Eigen::VectorXd r0)
    : CopyableFactor(BlocksOf(linearization_point),
                     NoiseModel::FromCovariance(Eigen::MatrixXd::Identity(r0.size(), r0.size()),
                                                "linearized_prior", static_cast<int>(r0.size()))),
      point_(std::move(linearization_point)),
      a_(std::move(a)),
      r0_(std::move(r0)) {
  if (a_.cols() != point_.Dim() || a_.rows() != r0_.size()) {
    throw std::invalid_argument("linearized_prior: A is " + std::to_string(a_.rows()) + "x" +
                                std::to_string(a_.cols()) + ", expected " +
                                std::to_string(r0_.size()) + "x" + std::to_string(point_.Dim()));
  }
  internal::RequireFinite(a_, "linearized_prior", "A");
  internal::RequireFinite(r0_, "linearized_prior", "r_0");
}

bool LinearizedPrior::Evaluate(double const* const* parameters, double* residual,
                               double** jacobians) const {
  thread_local Eigen::VectorXd delta;
  delta.resize(point_.Dim());
  Deviation(point_, parameters, delta, nullptr);
  Eigen::Map<Eigen::VectorXd> r(residual, r0_.size());
  r = r0_ + a_ * delta;
  for (size_t i = 0; jacobians != nullptr && i < point_.blocks().size(); ++i) {
    if (jacobians[i] == nullptr) continue;
    const lie::CompositeState::Block& block = point_.blocks()[i];
    MapJacobian(jacobians[i], static_cast<int>(r0_.size()), block.dim) =
        a_.middleCols(block.offset, block.dim);
  }
  return lie::AllFinite(r);
}

}  // namespace dclipse::factors
