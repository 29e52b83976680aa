// A factor graph over state blocks on their manifolds, and the one way from
// it to a Ceres problem: the maximum a posteriori estimate
//
//   X* = argmin_X  sum_f |S_f r_f(X_f)|^2,
//
// where X_f are the variables factor f's keys name and S_f its
// square-root information (factors::FactorCostFunction whitens r_f), and
// its marginal covariances in the tangent spaces at X* (right perturbation,
// X = X* (+) xi):
//
//   Sigma = (J^T J)^-1,   J = d [S_f r_f(X* (+) xi)]_f / d xi  at xi = 0,
//
// of which MarginalCovariances returns, for each set B of variables asked
// for, the joint block Sigma_BB (the blocks of B stacked in B's order,
// cross-covariances included). This is the Laplace approximation
// X ~ X* (+) N(0, Sigma): the batch estimator's marginals (filters/batch.h),
// the consensus fusion's P* (consensus/fusion.h).
//
// Variables are lie::BlockKey (robot, part, step); each carries its group's
// lie manifold (lie/ceres_manifold.h). A factor is bound to the variables
// its own keys name, as GTSAM's NonlinearFactor::keys(): to use a factor
// built for other blocks (a measurement of the current state, step 0, at key
// frame k), add factor->AtStep(k) or factor->Rekeyed(keys).
//
// The solver's settings are set here and nowhere else:
//  - Levenberg-Marquardt with an initial trust region of 1e12, so that the
//    first steps are Gauss-Newton steps: the problems are well posed and
//    near-linear, and LM's default damping would otherwise stop on the
//    function tolerance ~sqrt(tol) short of the optimum;
//  - the linear algebra (SolveOptions::linear_algebra), chosen by the
//    caller because it knows the problem's structure, and because a choice
//    by size would change a result's rounding whenever its problem crossed
//    the threshold:
//      kSparse  Cholesky of the normal equations with SuiteSparse, and the
//               covariances by a selected inversion of J^T J (below):
//               problems over trajectories, whose Jacobians are sparse;
//      kDense   dense QR, and the covariances by a dense Cholesky
//               factorization of J^T J: problems of a few blocks such as
//               the fusion of two beliefs;
//  - no logging.
// A solve with Minimizer::kGaussNewton (sparse linear algebra only) does
// not go through Ceres: each iteration forms the normal equations
// H = J^T J, g = J^T S r over the factors at once, on a pattern built once
// and kept until the graph's variables or factors change
// (filters/normal_equations.h), and steps by delta = -H^-1 g. It stops,
// converged, where
//  - the gradient's largest entry is within gradient_tolerance;
//  - the linearized cost's decrease along the step, -g^T delta / 2, is
//    within function_tolerance of the cost: the step is not taken (Ceres
//    does not take a step whose cost change is within the tolerance);
//  - the step's norm is within parameter_tolerance of the norm of the
//    variables' ambient values: not taken either;
//  - a taken step changed the cost by no more than function_tolerance of it
//    (a step that raises it that little is undone).
// A step that raises the cost by more, or that cannot be evaluated, is
// halved, up to 30 times, and the solve then ends where it was (usable, not
// converged). Where H fails the pivot test below (a direction that the
// factors do not constrain at the current values), the solve goes on from
// there with Levenberg-Marquardt, whose damping Ceres applies. Ceres'
// minimizer (Levenberg-Marquardt with the huge initial trust region above)
// takes the same Gauss-Newton steps on these problems, with more work
// around each: the batch of an S1 trial of 17 robots (76,551 tangent
// dimensions, 842,000 ranges) took 2.09 and 1.28 s for its two solves with
// Ceres, 1.04 and 0.50 s here (before the predicted-decrease stop, which
// saves a pass over the factors per solve), to the same cost within 1e-13;
// the batch's NEES agrees with Ceres' to 1e-6 relative (S1, 17 robots, 20
// trials).
// The covariance paths start from the factors' own tangent Jacobians
// whitened by S_f, a column block per variable that factors involve, in
// the order they were added: the dense one from J (a row block per factor),
// the sparse one from the normal equations that Gauss-Newton forms.
// They are not ceres::Covariance's, for two reasons. It orders J's columns
// by the parameter blocks' addresses, so its rounding depends on the heap's
// history, and two robots fusing the same two beliefs, which must agree to
// the last bit (consensus/fusion.h), could not rely on it; here a
// covariance depends only on the graph and the order it was built in. And
// it is slow: DENSE_SVD took about 40% and 50% more time per fusion of
// three and nine SE(2) blocks (consensus_benchmark), and SPARSE_QR, which
// solves for every column asked for, took about 90% of a batch's time (a
// 30 s S1 trial, 3 robots: 3.6 of 4.0 s; the 60 s 3D trial: 52 of 55 s).
//
// The sparse covariances: H = J^T J (filters/normal_equations.h), with a
// block for every pair (a, b) that a set pairs, its variables in an
// approximate minimum degree order, is factored as H = L D L^T
// (filters/sparse_ldlt.h), and H^-1 is computed on L's pattern only (filters/selected_inversion.h),
// which holds every block asked for, in about the factorization's time.
// For the batch (single variables) the normal equations, their ordering
// and their factorization are those its Gauss-Newton solve kept where they
// are the solution's (its predicted-decrease stop), and the inversion
// alone remains: about 10% of an S1 trial's batch (17 robots). H is summed factor by factor, not
// formed as the product of an assembled J, and rounds differently; both
// agree with ceres::Covariance to 1e-9 (marginal_covariance_test).
// The price of the normal
// equations is accuracy: forming and factoring H squares J's condition
// number, so the covariances carry relative errors of about
// eps * cond(diag(H)^-1/2 H diag(H)^-1/2), measured against a long double
// inversion: 2e-10 (S1, 3 robots) and 4e-8 (3D, 20 s), where SPARSE_QR's
// were 2e-13 and 1e-11. The batch's NEES and W2 moved by up to 2e-10 (S1)
// and 6e-9 (3D); far below what the Laplace approximation itself neglects.
// H must pass the pivot test with min_pivot_ratio 1e-12: every pivot d_j
// above 1e-12 H_jj, i.e. no column of J within 1e-6 rad of the
// span of those eliminated before it. The batch's problems have ratios
// above 1e-7 (3D) and 1e-4 (S1); rank-deficient ones have them at rounding
// (|d_j| / H_jj below 1e-14 on chains of thousands of poses).
//
// Contract: Solve throws std::invalid_argument for Gauss-Newton with dense
// linear algebra or with record_linearization_point. AddVariable, AddFactor
// and MarginalCovariances throw
// std::invalid_argument with a message naming the variable, or the factor
// type, block index and key, for a key that is not a variable (or is
// already one), a factor block whose group or tangent size differs from its
// variable's, a factor that names a variable twice, and a non-finite
// initial value. Solve never throws for a bad solve: its summary says
// whether the solution is usable. MarginalCovariances returns std::nullopt
// where the covariance is undefined: a variable of a set that no factor
// involves (it has no column in J), J rank-deficient anywhere (e.g. a
// variable only partly constrained; dense: J^T J's reciprocal condition
// number below 1e-14; sparse: a pivot below the test above), or a residual
// that cannot be evaluated at the current values. Covariances are symmetric
// to rounding (the sparse path's exactly: each pair of entries is one
// value).
#ifndef DCLIPSE_FILTERS_FACTOR_GRAPH_H_
#define DCLIPSE_FILTERS_FACTOR_GRAPH_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/manifold.h>
#include <ceres/problem.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "factors/factor.h"
#include "lie/composite.h"
#include "lie/inline_vector.h"

namespace dclipse::filters {

// How the linear systems of a solve and of its covariances are solved (see
// the file comment).
enum class LinearAlgebra { kSparse, kDense };

// The dense covariance path's test of J^T J: its reciprocal condition
// number (Eigen's LLT estimate; ceres::Covariance's default threshold) must
// be at least this for its inverse to be a covariance.
inline constexpr double kMinReciprocalCondition = 1e-14;

// How a solve minimizes the cost (see the file comment).
enum class Minimizer { kLevenbergMarquardt, kGaussNewton };

struct SolveOptions {
  Minimizer minimizer = Minimizer::kLevenbergMarquardt;
  int max_iterations = 50;
  int num_threads = 1;
  // Convergence: relative cost change, gradient and step tolerances.
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  LinearAlgebra linear_algebra = LinearAlgebra::kSparse;
  // Record in SolveSummary::linearization_point where the solution's last
  // Gauss-Newton step was linearized: the values before the last accepted
  // step, or the solution itself if the last step was rejected (or none was
  // taken), so that final = point (+) step. Costs a copy of the values per
  // iteration. Levenberg-Marquardt only.
  bool record_linearization_point = false;
};

struct SolveSummary {
  // The solution can be used: converged, hit the iteration cap, or (Gauss-
  // Newton) found no step that lowers the cost from where it stopped.
  bool usable = false;
  bool converged = false;  // a convergence criterion was met
  // Levenberg-Marquardt: Ceres' iterations, iteration 0 (the start)
  // included. Gauss-Newton: the steps tried.
  int iterations = 0;
  // Levenberg-Marquardt: iterations whose step did not lower the cost.
  // Gauss-Newton: the halvings of its steps.
  int rejected_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  std::string report;  // Ceres' brief report, or Gauss-Newton's
  // With SolveOptions::record_linearization_point, every variable's value
  // there; empty otherwise.
  std::map<lie::BlockKey, lie::BlockValue> linearization_point;
};

class FactorGraph {
 public:
  // Factors added one after another over the same variables share one Ceres
  // residual block, up to `max_stacked_rows` rows (1: a block per factor).
  // Ceres' work per residual block is then done once for them; a batch
  // over thousands of ranging epochs, four tag pairs each, takes 18% less
  // time with 16 (S1, 17 robots: 12.0 -> 9.8 s). The solution is the same
  // but for rounding: J^T J sums a block's rows before adding them (the
  // batch's aRMSE moved by 1e-11 relative, its NEES and W2 by 2e-10 in S1
  // and 4e-9 in 3D, the size of the normal equations' own rounding,
  // below).
  explicit FactorGraph(int max_stacked_rows = 1);
  ~FactorGraph();
  FactorGraph(const FactorGraph&) = delete;
  FactorGraph& operator=(const FactorGraph&) = delete;

  // Adds a variable with its initial value (its group is the value's).
  void AddVariable(const lie::BlockKey& key, const lie::BlockValue& initial);

  // Adds a factor over the variables its blocks' keys name.
  void AddFactor(std::shared_ptr<const factors::Factor> factor);

  // Switches off factor `index` (0-based, in the order added): it no
  // longer contributes to the cost, the solution or the covariances, as if
  // it had never been added. Throws std::out_of_range for an index that is
  // not a factor's. Its residual block stays in the Ceres problem,
  // evaluated as zero, so that dropping a few factors of a large problem
  // (the batch's gate) needs no rebuild; the zero rows add exact zeros to
  // every sum of the solve, whose rounding is the rebuilt problem's
  // wherever the dropped factors leave the sparsity of J^T J (which orders
  // the elimination) as it was.
  void Drop(size_t index);

  // Marginalizes the variables `keys` (M) out of the problem, as a sliding
  // window drops its oldest node: every factor that involves one of them is
  // linearized at the current values, 1/2 |S r + J delta|^2 with
  // J = [J_M J_K] over M and the other variables K those factors involve
  // (the Markov blanket), and these factors and M are replaced by their
  // marginal, min over delta_M, a quadratic over K in the tangent space at
  // K's current values X_bar_K (the Schur complement):
  //   H = J^T J,  b = J^T S r,
  //   information  Lambda = H_KK - H_KM H_MM^-1 H_MK,
  //   gradient     g = b_K - H_KM H_MM^-1 b_M,
  // added as a factors::LinearizedPrior over K at X_bar_K
  // (A^T A = Lambda, A^T r_0 = g, over Lambda's informative directions) and
  // returned (null if K is empty or Lambda informs nothing). The prior keeps
  // its linearization point X_bar_K for as long as it lives; a later
  // marginalization linearizes it, like every factor, where the variables
  // are then.
  // With a linearization point, a factor whose variables all have a value
  // there is linearized there instead, and moved along the step to the
  // current values: S r + J (X (-) X_point), the same J (the first-estimate
  // convention; a solver's last step linearized its factors there).
  // Throws std::invalid_argument for a key that is not a variable or is
  // named twice, and std::runtime_error (the problem unchanged) if a factor
  // cannot be evaluated or H_MM is not positive definite (M not fully
  // constrained by the factors that involve it).
  using Values = std::map<lie::BlockKey, lie::BlockValue>;
  std::shared_ptr<const factors::Factor> Marginalize(const std::vector<lie::BlockKey>& keys,
                                                     const Values* linearization_point = nullptr);

  // Minimizes the cost from the variables' current values, which it leaves
  // at the solution.
  SolveSummary Solve(const SolveOptions& options = {});

  const lie::BlockValue& Value(const lie::BlockKey& key) const;
  // The variables' keys, in key order.
  std::vector<lie::BlockKey> Keys() const;

  // Per factor, in the order added: r^T r of its whitened residual at the
  // current values (a chi-square gate's statistic), NaN for a dropped factor
  // and for one that cannot be evaluated there. Read from the last
  // Gauss-Newton linearization where that was at the current values (the
  // usual end of a solve), without evaluating a factor again.
  std::vector<double> WhitenedSquaredResiduals() const;

  // The joint tangent-space covariance of each set of variables (distinct
  // keys) at the current values, with options.linear_algebra's
  // factorization (on one thread); with a linearization point, each
  // factor's Jacobian there as Marginalize's.
  std::optional<std::vector<Eigen::MatrixXd>> MarginalCovariances(
      const std::vector<std::vector<lie::BlockKey>>& sets, const SolveOptions& options = {},
      const Values* linearization_point = nullptr);

 private:
  struct Variable {
    lie::BlockKey key;
    lie::BlockValue value;  // the parameter block's storage: Ceres holds its address
    std::unique_ptr<ceres::Manifold> manifold;
    int num_factors = 0;  // the factors that involve it
  };
  // A factor's variables, one per block: inline as the factor's blocks are.
  using BoundVariables = lie::InlineVector<Variable*, factors::BlockSpecs::inline_capacity()>;

  class StackedCost;
  class GaussNewton;
  SolveSummary SolveGaussNewton(const SolveOptions& options);
  // The graph's normal equations, kept until its variables or factors
  // change.
  GaussNewton& KeptEquations();
  // Forgets the kept normal equations (their pattern is the graph's).
  void StructureChanged();
  struct BoundFactor {
    std::shared_ptr<const factors::Factor> factor;
    BoundVariables variables;
    StackedCost* stack;  // its residual block's cost (null before the problem)
    int member;          // its place in it
    bool dropped = false;
    bool marginalized = false;  // removed with its residual block (then also dropped)
  };
  // S J, the whitened tangent Jacobian at the current values: a row block
  // per factor, in the order added, and a column block per variable that
  // factors involve, in the order added.
  struct Jacobian {
    Eigen::SparseMatrix<double> whitened;
    std::map<const Variable*, int> offsets;  // each variable's first column
  };

  const Variable& Find(const lie::BlockKey& key, const char* caller) const;
  // The variable that block `index` of the factor names; throws unless it
  // exists, has the block's group and size, and no earlier block names it.
  Variable& BoundVariable(const factors::Factor& factor, size_t index);
  // The sets' variables; throws for an unknown key or a key twice in a set.
  std::vector<std::vector<const Variable*>> SetVariables(
      const std::vector<std::vector<lie::BlockKey>>& sets) const;
  // Empty if a residual cannot be evaluated.
  std::optional<Jacobian> ComputeJacobian(const Values* point = nullptr) const;
  // A factor's whitened linearization at the current values, or at `point`
  // (moved to the current values) if it has all the factor's variables;
  // empty if it cannot be evaluated.
  std::optional<factors::WhitenedLinearization> LinearizeAt(const BoundFactor& bound,
                                                            const Values* point) const;
  // The factors (indices into factors_) that involve one of `variables`.
  std::vector<size_t> FactorsOf(const std::vector<const Variable*>& variables) const;
  // Removes the variables, with the factors that involve them, from the
  // problem and from the graph.
  void Remove(const std::vector<const Variable*>& variables, const std::vector<size_t>& factors);

  std::map<lie::BlockKey, Variable> variables_;  // node-stable
  std::vector<const Variable*> insertion_order_;
  std::vector<BoundFactor> factors_;
  // Ceres' problem, built at the first Ceres solve and kept up to date
  // from then on (or at the first Remove, whose reordering of Ceres' blocks
  // a later build would not repeat): a graph that only Gauss-Newton solves
  // never builds it (S1 with 17 robots, 4 batch trials: 12.3-13.3 s with
  // it, 9.5-10.3 s without).
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Problem& CeresProblem();
  std::unique_ptr<GaussNewton> equations_;
  // The residual block that factors over the same variables as the last
  // one join, added to the problem when a factor over other variables
  // comes, or at Solve or Marginalize; before the problem is built, the
  // factor indices where those calls closed it.
  const int max_stacked_rows_;
  std::unique_ptr<StackedCost> open_stack_;
  std::vector<double*> open_stack_blocks_;
  std::vector<size_t> stack_breaks_;
  void CloseStack();
  // Adds a factor to the open stack, or to a new one.
  void Stack(BoundFactor& bound);
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_FACTOR_GRAPH_H_
