// The batch (MAP) estimator: one factor graph (filters/factor_graph.h) over
// whole trajectories, one variable per robot block per key frame
// (lie::BlockKey::step), and the same factors as the EKF, each over the
// variables its keys name (a measurement of the current state goes to key
// frame k as factor.AtStep(k)). It is anchored by whatever Prior factors the
// caller adds (typically one on each robot's first state). Several robots'
// trajectories live in one problem, linked by inter-robot factors.
//
// Solve() minimizes sum |S_f r_f|^2 with the factor graph's sparse linear
// algebra, by default with its Gauss-Newton minimizer on the normal
// equations (BatchOptions; Ceres' Levenberg-Marquardt reaches the same
// minimum, factor_graph.h, in 1.6 to 1.7 times the time on S1 trials), and,
// if asked, computes the marginal covariance of the variables asked for in
// their tangent spaces, the batch counterpart of the EKF's covariance.
//
// Outliers, the counterpart of the EKF's NIS gate: with a gate, a first
// solve is followed by a test of every measurement factor (AddMeasurement)
// at the solution, |S_f r_f(X*)|^2 > ChiSquareQuantile(p, dim r_f); the
// factors that fail it are dropped (counted per type, "<type>/gated";
// FactorGraph::Drop) and the problem is solved again from the first
// solution. Process factors
// (priors, RMIs: AddFactor) are never gated.
#ifndef DCLIPSE_FILTERS_BATCH_H_
#define DCLIPSE_FILTERS_BATCH_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "factors/factor.h"
#include "filters/factor_graph.h"
#include "lie/composite.h"

namespace dclipse::filters {

struct BatchOptions : SolveOptions {
  BatchOptions() { minimizer = Minimizer::kGaussNewton; }  // see the file comment
  bool compute_covariances = true;
  // The variables whose marginal covariances Solve computes; all if empty.
  // (One selected inversion gives them all, at about the cost of one
  // factorization of J^T J, whichever are asked for.)
  std::vector<lie::BlockKey> covariance_keys;
  // The gate's probability; >= 1 disables it.
  double gate_probability = 1.0;
};

struct BatchResult : SolveSummary {
  bool covariances_computed = false;
  std::map<std::string, long> gated;  // "<type>/gated": factors dropped by the gate
};

class BatchEstimator {
 public:
  // Adds a variable with its initial value; throws std::invalid_argument if
  // it exists or the value is not finite.
  void AddVariable(const lie::BlockKey& key, const lie::BlockValue& initial);

  // Adds a factor over the variables its keys name; throws
  // std::invalid_argument if one is not a variable of the block's group and
  // size (FactorGraph::AddFactor).
  void AddFactor(std::shared_ptr<const factors::Factor> factor);
  // The same for a measurement's factor, which the gate tests.
  void AddMeasurement(std::shared_ptr<const factors::Factor> factor);

  BatchResult Solve(const BatchOptions& options = {});

  const lie::BlockValue& Value(const lie::BlockKey& key) const { return graph_.Value(key); }
  // Tangent-space marginal covariance of a variable; throws std::logic_error
  // if Solve() did not compute covariances.
  const Eigen::MatrixXd& Covariance(const lie::BlockKey& key) const;

 private:
  // The measurements that fail the gate at the current solution (a dropped
  // one does not fail again: a second Solve gates only the others).
  std::vector<bool> GateFailures(const BatchOptions& options) const;

  // Its ranging epochs' factors share residual blocks (FactorGraph).
  FactorGraph graph_{16};
  struct Entry {  // one per factor of graph_, in the same order
    std::shared_ptr<const factors::Factor> factor;
    bool measurement = false;
  };
  std::vector<Entry> factors_;
  std::map<lie::BlockKey, Eigen::MatrixXd> covariances_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_BATCH_H_
