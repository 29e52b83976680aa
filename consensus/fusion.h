// MLG fusion (the paper's section "Consensus Distribution of Shared States";
// ARCHITECTURE.md step 2): the consensus distribution of a shared state from
// several Gaussian beliefs over the same blocks, X ~ X_hat_n (+) N(0, P_n),
//
//   X* = argmin_X  sum_n |r_n(X)|^2_{P_n^-1},   r_n(X) = X (-) X_hat_n,
//   P*  = (sum_n G_n^T P_n^-1 G_n)^-1,           G_n = dr_n/dxi = JrInv(r_n(X*)),
//
// solved as a factor graph (filters/factor_graph.h) with one variable per
// shared block and one multi-block factors::Prior per belief, the residual
// whose whitened value is distributed as N(0, I) under each belief (the
// right-perturbation reading of ARCHITECTURE.md's e_n = X_hat_n (-) X, to
// first order -r_n). The P_n are the CI-inflated covariances (consensus/ci).
// P* is the factor graph's joint marginal covariance of all the blocks at
// X*, (J^T J)^-1 with J the stacked whitened Jacobians S_n G_n.
//
// Initialization (ARCHITECTURE.md): X_op = X_hat_0 (+) alpha (X_hat_1 (-)
// X_hat_0), alpha = 0.5, i.e. towards the second belief; with one belief,
// X_op = X_hat_0 (and X* = X_hat_0, P* = P_0). The answer at convergence
// does not depend on it; the order of the beliefs only matters to rounding,
// so two robots that must agree to the last bit pass them in the same order
// (consensus/strategy: the lower robot id first).
#ifndef DCLIPSE_CONSENSUS_FUSION_H_
#define DCLIPSE_CONSENSUS_FUSION_H_

#include <vector>

#include "filters/ekf.h"
#include "filters/factor_graph.h"

namespace dclipse::consensus {

// The solve of a fusion: dense linear algebra (a few blocks), and
// tolerances tighter than a batch problem's, so that X* is converged to
// rounding.
filters::SolveOptions FusionSolveOptions();

struct FusionOptions {
  double initialization_alpha = 0.5;
  filters::SolveOptions solve = FusionSolveOptions();
};

struct FusionResult {
  filters::Belief fused;  // X*, P* (tangent at X*), the beliefs' block order
  int iterations = 0;
  bool converged = false;
};

// Throws std::invalid_argument if there is no belief, the beliefs differ in
// layout (keys, groups, order) or a covariance is not symmetric positive
// definite, and std::runtime_error if the solver fails.
FusionResult FuseBeliefs(const std::vector<filters::Belief>& beliefs,
                         const FusionOptions& options = {});

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_FUSION_H_
