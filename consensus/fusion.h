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
//
// Two solvers of the same problem (FusionOptions::solver):
//  - kCeres, the general path: the factor graph above, Ceres'
//    Levenberg-Marquardt and FactorGraph::MarginalCovariances;
//  - kDirect (the default): the paper's Gauss-Newton (eq. prop_consensus,
//    X_op <- X_op (+) epsilon until convergence) on the same residuals and
//    Jacobians (factors::Prior's Evaluate, whitened by its noise model),
//      H = sum_n G_n^T P_n^-1 G_n,  g = sum_n G_n^T P_n^-1 r_n,
//      X <- X (+) delta,  delta = -H^-1 g,
//    with Ceres' stopping rules at the same tolerances (options.solve):
//    |g|_inf <= gradient_tolerance, |delta| <= parameter_tolerance
//    (|X| + parameter_tolerance) with |X| the norm of the blocks' ambient
//    entries, or a cost change <= function_tolerance * cost (the last two
//    discard the step, as Ceres does); then P* = H^-1 at X*, from the
//    Cholesky factor that gave the last step. It is the Ceres path without
//    a trust region, whose radius (1e12) does not bind while the steps
//    decrease the cost. A step that raises the cost by no more than its
//    rounding (1e-12 relative) ends the iteration there, as it ends Ceres'
//    (which rejects it and shrinks its region until a tolerance stops it);
//    wherever a step raises it more, a residual is not finite, H is not
//    positive definite to a reciprocal condition of filters::
//    kMinReciprocalCondition or the iterations run out, FuseBeliefs hands
//    the problem to the Ceres path, whose answer, warnings and exceptions
//    are then the result. Both thus stop where the cost stops falling in
//    floating point, which fixes X* only to about sqrt(1e-16 cost) in the
//    fused metric: where both take the same steps, X* and P* agree to
//    1e-12; otherwise (Ceres taking more, smaller steps at the cost's
//    resolution, or large disagreements and rotations near pi, where the
//    Newton decrement left is up to 3e-7 fused standard deviations) to
//    1e-6 in the fused metric |X_d (-) X_c|_{P*^-1} and 1e-7 relative in P*
//    (test/consensus/fusion_test.cc). The direct path costs a fraction of
//    the Ceres path (README, Benchmarks).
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

enum class FusionSolver { kDirect, kCeres };

struct FusionOptions {
  double initialization_alpha = 0.5;
  FusionSolver solver = FusionSolver::kDirect;
  filters::SolveOptions solve = FusionSolveOptions();
};

struct FusionResult {
  filters::Belief fused;  // X*, P* (tangent at X*), the beliefs' block order
  // Ceres' iterations (iteration 0 included), or the direct path's
  // linearizations.
  int iterations = 0;
  // Ceres' iterations whose step it rejected (0 on the direct path, which
  // stops at its first step that does not lower the cost).
  int rejected_steps = 0;
  bool converged = false;
};

// Throws std::invalid_argument if there is no belief, the beliefs differ in
// layout (keys, groups, order) or a covariance is not symmetric positive
// definite, and std::runtime_error if the solver fails.
FusionResult FuseBeliefs(const std::vector<filters::Belief>& beliefs,
                         const FusionOptions& options = {});

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_FUSION_H_
