// The batch (MAP) estimator: one Ceres problem over whole trajectories, one
// parameter block per robot state per time step (with its lie manifold), and
// the same factors as the EKF through factors::FactorCostFunction. It is
// anchored by whatever Prior factors the caller adds (typically one on each
// robot's first state). Several robots' trajectories live in one problem,
// linked by inter-robot factors.
//
// Solve() minimizes sum |S_f r_f|^2 with a sparse solver (SuiteSparse
// Cholesky on the normal equations) and, if asked, computes the marginal
// covariance of every variable in its tangent space (ceres::Covariance),
// the batch counterpart of the EKF's covariance.
#ifndef DCLIPSE_FILTERS_BATCH_H_
#define DCLIPSE_FILTERS_BATCH_H_

#include <map>
#include <memory>
#include <vector>

#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>

#include "factors/factor.h"
#include "lie/composite.h"

namespace dclipse::filters {

// One block (robot, part) at one time step.
struct VariableKey {
  int robot = 0;
  int part = 0;
  int step = 0;

  friend bool operator<(const VariableKey& a, const VariableKey& b) {
    if (a.robot != b.robot) return a.robot < b.robot;
    if (a.part != b.part) return a.part < b.part;
    return a.step < b.step;
  }
  friend bool operator==(const VariableKey& a, const VariableKey& b) {
    return a.robot == b.robot && a.part == b.part && a.step == b.step;
  }
};

std::string ToString(const VariableKey& key);

struct BatchOptions {
  int max_iterations = 50;
  int num_threads = 1;
  bool compute_covariances = true;
  // Convergence: relative cost change, gradient and step tolerances.
  double function_tolerance = 1e-12;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
};

struct BatchResult {
  bool usable = false;  // the solution can be used (converged or hit the iteration cap)
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  bool covariances_computed = false;
  std::string report;  // Ceres' brief report
};

class BatchEstimator {
 public:
  BatchEstimator();
  ~BatchEstimator();
  BatchEstimator(const BatchEstimator&) = delete;
  BatchEstimator& operator=(const BatchEstimator&) = delete;

  // Adds a variable with its initial value; throws std::invalid_argument if
  // it exists or the value is not finite.
  void AddVariable(const VariableKey& key, const lie::BlockValue& initial);

  // Adds a factor over the given variables (one per factor block, same
  // order, matching group and size); throws std::invalid_argument otherwise.
  void AddFactor(std::shared_ptr<const factors::Factor> factor,
                 const std::vector<VariableKey>& variables);

  BatchResult Solve(const BatchOptions& options = {});

  const lie::BlockValue& Value(const VariableKey& key) const;
  // Tangent-space marginal covariance of a variable; throws std::logic_error
  // if Solve() did not compute covariances.
  const Eigen::MatrixXd& Covariance(const VariableKey& key) const;

 private:
  std::map<VariableKey, lie::BlockValue> values_;  // node-stable: Ceres holds pointers
  std::map<VariableKey, std::unique_ptr<ceres::Manifold>> manifolds_;
  std::map<VariableKey, Eigen::MatrixXd> covariances_;
  std::unique_ptr<ceres::Problem> problem_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_BATCH_H_
