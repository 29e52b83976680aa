#include "filters/batch.h"

#include <stdexcept>
#include <string>

#include <ceres/covariance.h>

#include "factors/ceres_cost.h"
#include "lie/ceres_manifold.h"

namespace dclipse::filters {

std::string ToString(const VariableKey& key) {
  return "(robot " + std::to_string(key.robot) + ", part " + std::to_string(key.part) + ", step " +
         std::to_string(key.step) + ")";
}

BatchEstimator::BatchEstimator() {
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
}

BatchEstimator::~BatchEstimator() = default;

void BatchEstimator::AddVariable(const VariableKey& key, const lie::BlockValue& initial) {
  if (values_.count(key) > 0) {
    throw std::invalid_argument("BatchEstimator: variable " + ToString(key) + " already exists");
  }
  const int ambient = lie::AmbientSize(initial);
  if (!Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(initial), ambient).allFinite()) {
    throw std::invalid_argument("BatchEstimator: initial value of " + ToString(key) +
                                " is not finite");
  }
  auto [it, inserted] = values_.emplace(key, initial);
  double* data = lie::MutableAmbientData(it->second);
  const int dof = lie::TangentDim(initial);
  manifolds_[key] = lie::MakeManifold(lie::KindOf(initial), dof);
  problem_->AddParameterBlock(data, ambient, manifolds_[key].get());
}

void BatchEstimator::AddFactor(std::shared_ptr<const factors::Factor> factor,
                               const std::vector<VariableKey>& variables) {
  const auto& specs = factor->blocks();
  if (specs.size() != variables.size()) {
    throw std::invalid_argument("BatchEstimator::AddFactor: " + factor->type() + " has " +
                                std::to_string(specs.size()) + " blocks, given " +
                                std::to_string(variables.size()) + " variables");
  }
  std::vector<double*> blocks;
  for (size_t i = 0; i < specs.size(); ++i) {
    const auto it = values_.find(variables[i]);
    if (it == values_.end()) {
      throw std::invalid_argument("BatchEstimator::AddFactor: no variable " +
                                  ToString(variables[i]));
    }
    if (lie::KindOf(it->second) != specs[i].kind || lie::TangentDim(it->second) != specs[i].dof) {
      throw std::invalid_argument("BatchEstimator::AddFactor: " + factor->type() + " block " +
                                  std::to_string(i) + " does not match variable " +
                                  ToString(variables[i]));
    }
    blocks.push_back(lie::MutableAmbientData(it->second));
  }
  problem_->AddResidualBlock(new factors::FactorCostFunction(std::move(factor)), nullptr, blocks);
}

BatchResult BatchEstimator::Solve(const BatchOptions& options) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = options.num_threads;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.logging_type = ceres::SILENT;
  // A large initial trust region makes the first steps Gauss-Newton steps:
  // the problems here are well posed and near-linear, and LM's default
  // damping would otherwise stop on the function tolerance ~sqrt(tol) short
  // of the optimum.
  solver.initial_trust_region_radius = 1e12;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, problem_.get(), &summary);

  BatchResult result;
  result.usable = summary.IsSolutionUsable();
  result.iterations = static_cast<int>(summary.iterations.size());
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.solve_time_s = summary.total_time_in_seconds;
  result.report = summary.BriefReport();
  covariances_.clear();
  if (!options.compute_covariances || !result.usable) return result;

  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  covariance_options.num_threads = options.num_threads;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (const auto& [key, value] : values_) {
    pairs.emplace_back(lie::AmbientData(value), lie::AmbientData(value));
  }
  if (!covariance.Compute(pairs, problem_.get())) return result;
  for (const auto& [key, value] : values_) {
    const int dof = lie::TangentDim(value);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> block(dof, dof);
    const double* data = lie::AmbientData(value);
    covariance.GetCovarianceBlockInTangentSpace(data, data, block.data());
    covariances_[key] = block;
  }
  result.covariances_computed = true;
  return result;
}

const lie::BlockValue& BatchEstimator::Value(const VariableKey& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) {
    throw std::invalid_argument("BatchEstimator::Value: no variable " + ToString(key));
  }
  return it->second;
}

const Eigen::MatrixXd& BatchEstimator::Covariance(const VariableKey& key) const {
  const auto it = covariances_.find(key);
  if (it == covariances_.end()) {
    throw std::logic_error("BatchEstimator::Covariance: no covariance for " + ToString(key) +
                           " (solve with compute_covariances first)");
  }
  return it->second;
}

}  // namespace dclipse::filters
