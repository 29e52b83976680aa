// The batch (MAP) estimator: one factor graph (filters/factor_graph.h) over
// whole trajectories, one variable per robot block per key frame
// (lie::BlockKey::step), and the same factors as the EKF, each over the
// variables its keys name (a measurement of the current state goes to key
// frame k as factor.AtStep(k)). It is anchored by whatever Prior factors the
// caller adds (typically one on each robot's first state). Several robots'
// trajectories live in one problem, linked by inter-robot factors.
//
// Solve() minimizes sum |S_f r_f|^2 with the factor graph's sparse linear
// algebra by default and, if asked, computes the marginal covariance of
// every variable in its tangent space, the batch counterpart of the EKF's
// covariance.
#ifndef DCLIPSE_FILTERS_BATCH_H_
#define DCLIPSE_FILTERS_BATCH_H_

#include <map>
#include <memory>

#include <Eigen/Core>

#include "factors/factor.h"
#include "filters/factor_graph.h"
#include "lie/composite.h"

namespace dclipse::filters {

struct BatchOptions : SolveOptions {
  bool compute_covariances = true;
  // The variables whose marginal covariances Solve computes; all if empty.
  // (Their cost grows with the number asked for: ask for the ones needed.)
  std::vector<lie::BlockKey> covariance_keys;
};

struct BatchResult : SolveSummary {
  bool covariances_computed = false;
};

class BatchEstimator {
 public:
  // Adds a variable with its initial value; throws std::invalid_argument if
  // it exists or the value is not finite.
  void AddVariable(const lie::BlockKey& key, const lie::BlockValue& initial) {
    graph_.AddVariable(key, initial);
  }

  // Adds a factor over the variables its keys name; throws
  // std::invalid_argument if one is not a variable of the block's group and
  // size (FactorGraph::AddFactor).
  void AddFactor(std::shared_ptr<const factors::Factor> factor) {
    graph_.AddFactor(std::move(factor));
  }

  BatchResult Solve(const BatchOptions& options = {});

  const lie::BlockValue& Value(const lie::BlockKey& key) const { return graph_.Value(key); }
  // Tangent-space marginal covariance of a variable; throws std::logic_error
  // if Solve() did not compute covariances.
  const Eigen::MatrixXd& Covariance(const lie::BlockKey& key) const;

 private:
  FactorGraph graph_;
  std::map<lie::BlockKey, Eigen::MatrixXd> covariances_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_BATCH_H_
