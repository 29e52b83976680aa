// Prior: a Gaussian belief over one or several state blocks, with a joint
// tangent-space covariance P at the mean X_bar = (X_bar_1, .., X_bar_n):
//
//   r = [X_1 (-) X_bar_1; ..; X_n (-) X_bar_n],  X (-) X_bar = Log(X_bar^-1 X),
//   dr_i/dxi_i = JrInv(r_i),   dr_i/dxi_j = 0 for j != i,
//
// so r ~ N(0, P) when X ~ X_bar (+) N(0, P). Blocks may be of any group of a
// lie::CompositeState (SO2, SE2, SO3, SE3, SE23, Euclidean vectors of any
// size) and come in the mean's block order, with the mean's keys. This is
// the residual of the consensus (MLG fusion) problem and of the SoTA
// pseudomeasurement, e.g. three SE2 blocks with a 9x9 covariance.
//
// Contract: the constructor throws std::invalid_argument if the mean has no
// blocks or a block with non-finite entries, or if the covariance is not a
// mean.Dim() x mean.Dim() symmetric positive-definite matrix (through
// NoiseModel). Evaluate returns false only if the residual is not finite.
//
// LinearizedPrior: what a linearized problem leaves on some blocks when
// others are marginalized out (filters::FactorGraph::Marginalize), kept at
// its linearization point X_bar with first-estimate Jacobians:
//
//   r = r_0 + A [X_1 (-) X_bar_1; ..; X_n (-) X_bar_n],   dr/dxi_i = A_i,
//
// with A = [A_1 .. A_n] (m x dim) and r_0 whitened already (unit noise).
// Its cost 1/2 |r|^2 is the marginal's to second order at X_bar, and its
// Jacobian stays the one at X_bar wherever the blocks move (the derivative
// of r is A_i JrInv(X_i (-) X_bar_i), equal at X_bar): the information the
// marginalization fixed, A^T A, is never re-derived at another point, which
// is the first-estimate remedy for the inconsistency that relinearizing
// marginalized information causes. A^T A may be singular (m < dim: a range
// informs some directions of a block only). Contract: throws
// std::invalid_argument for a point as Prior's mean, A without point.Dim()
// columns or with rows other than r_0's size, or non-finite A or r_0.
#ifndef DCLIPSE_FACTORS_PRIOR_H_
#define DCLIPSE_FACTORS_PRIOR_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "lie/composite.h"

namespace dclipse::factors {

class Prior final : public CopyableFactor<Prior> {
 public:
  static constexpr char kType[] = "prior";

  Prior(lie::CompositeState mean, const Eigen::MatrixXd& covariance);

  // A prior on a single block.
  template <class G>
  static Prior OnBlock(const lie::BlockKey& key, const typename G::Element& mean,
                       const Eigen::MatrixXd& covariance) {
    lie::CompositeState state;
    state.Add<G>(key, mean);
    return Prior(std::move(state), covariance);
  }

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;

 private:
  // X_bar, in block order; its keys are those the prior was built with,
  // which Rekeyed does not change (blocks() holds the factor's keys).
  lie::CompositeState mean_;
};

class LinearizedPrior final : public CopyableFactor<LinearizedPrior> {
 public:
  static constexpr char kType[] = "linearized_prior";

  LinearizedPrior(lie::CompositeState linearization_point, Eigen::MatrixXd a, Eigen::VectorXd r0);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;

 private:
  Prior deviation_;  // at X_bar, identity covariance: its residual is X (-) X_bar
  Eigen::MatrixXd a_;
  Eigen::VectorXd r0_;
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_PRIOR_H_
