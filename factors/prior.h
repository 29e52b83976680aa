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

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_PRIOR_H_
