// Reconditioning of a robot's full-state belief on a new belief of its shared
// states (paper, sec:direct_consensus; ARCHITECTURE.md, step 3).
//
// Robot i's full state splits into the shared blocks S (those it holds in
// common with its partner, whose consensus belief N_L(X*_S, P*_S) was just
// formed) and the unique blocks U (the rest). Its joint belief factors as
// p(S) p(U | S) (eq:joint_density), with the conditional (eq:conditional_dist)
//
//   p(U | S) = N_L(X_U (+) M (S (-) X_iS), P~_UU),
//   M = P_US P_SS^-1,  P~_UU = P_UU - M P_SU.
//
// Reconditioning keeps p(U | S) and replaces p(S) by the consensus: with
// S = X*_S (+) xi_S, xi_S ~ N(0, P*_S), and dx = X*_S (-) X_iS,
//
//   S (-) X_iS ~ dx + JrInv(dx) xi_S                        (eq:BCH_approx_recond)
//   U = X_U (+) (M (S (-) X_iS) + xi_U),  xi_U ~ N(0, P~_UU) (eq:exp_unique)
//     ~ (X_U (+) M dx) (+) (J_S xi_S + J_U xi_U)            (eqn:approx_2_BCH)
//
// with J_S = Jr(M dx) M JrInv(dx) and J_U = Jr(M dx). The new belief is
//
//   X_S <- X*_S,  X_U <- X_U (+) M dx,
//   P_i = [[P*_S, P*_S J_S^T], [J_S P*_S, J_S P*_S J_S^T + J_U P~_UU J_U^T]]
//
// (in S/U order; returned in the full state's layout). Jr of a composite
// state is block diagonal over its blocks (lie/composite.h). With X*_S = X_iS
// and P*_S = P_SS the belief is unchanged; for Euclidean blocks (Jr = I) this
// is the exact Gaussian answer.
#ifndef DCLIPSE_CONSENSUS_RECONDITION_H_
#define DCLIPSE_CONSENSUS_RECONDITION_H_

#include <vector>

#include "filters/ekf.h"
#include "lie/composite.h"

namespace dclipse::consensus {

// Replaces the marginal of the shared blocks S of the full-state belief
// `full` by `fused` = (X*_S, P*_S) and updates the unique blocks U (the
// other blocks of `full`, in its order) through p(U | S) as above. The shared
// blocks may sit anywhere in `full`'s layout. M is formed by a Cholesky solve
// with P_SS, a principal block of the positive definite full covariance (so
// P~_UU, its Schur complement, is positive definite too).
//
// shared_keys: the keys of S, in the order of fused.mean's blocks. Returns
// the new full-state belief with `full`'s layout (block order) and an exactly
// symmetric covariance; the shared blocks' elements are copied from
// fused.mean. If U is empty the result is `fused` reordered to `full`'s
// layout; if S is empty it is `full`.
//
// Throws std::invalid_argument, naming the key, if a shared key is repeated
// or absent from full.mean, if fused.mean's keys are not exactly shared_keys
// in that order, or if a shared block has another group or size in
// fused.mean than in full.mean; and, naming the belief, if a covariance does
// not match its mean's dimension or is not finite, symmetric and positive
// definite (lie::RequireCovariance).
filters::Belief Recondition(const filters::Belief& full,
                            const std::vector<lie::BlockKey>& shared_keys,
                            const filters::Belief& fused);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_RECONDITION_H_
