#include "consensus/fusion.h"

#include <memory>
#include <stdexcept>
#include <string>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "factors/ceres_cost.h"
#include "factors/prior.h"
#include "lie/ceres_manifold.h"

namespace dclipse::consensus {

FusionResult FuseBeliefs(const std::vector<filters::Belief>& beliefs,
                         const FusionOptions& options) {
  if (beliefs.empty()) throw std::invalid_argument("FuseBeliefs: no belief to fuse");
  const lie::CompositeState& first = beliefs.front().mean;
  std::vector<std::shared_ptr<const factors::Prior>> priors;
  for (size_t n = 0; n < beliefs.size(); ++n) {
    if (!beliefs[n].mean.SameLayout(first)) {
      throw std::invalid_argument("FuseBeliefs: belief " + std::to_string(n) +
                                  " is over other blocks than belief 0");
    }
    // The Prior checks the covariance (size, finite, symmetric, SPD).
    priors.push_back(std::make_shared<factors::Prior>(beliefs[n].mean, beliefs[n].covariance));
  }

  FusionResult result;
  lie::CompositeState x = first;
  if (beliefs.size() > 1) {
    x = first.Plus(options.initialization_alpha * beliefs[1].mean.Minus(first));
  }

  // The parameter blocks: a copy of each block value, which does not move
  // while the problem exists.
  std::vector<lie::BlockValue> values;
  for (const lie::CompositeState::Block& block : x.blocks()) values.push_back(block.value);
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;  // outlive the problem
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<double*> parameters;
  for (size_t b = 0; b < values.size(); ++b) {
    double* data = lie::MutableAmbientData(values[b]);
    manifolds.push_back(lie::MakeManifold(lie::KindOf(values[b]), x.blocks()[b].dim));
    problem.AddParameterBlock(data, lie::AmbientSize(values[b]), manifolds.back().get());
    parameters.push_back(data);
  }
  for (const auto& prior : priors) {
    problem.AddResidualBlock(new factors::FactorCostFunction(prior), nullptr, parameters);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.initial_trust_region_radius = 1e12;  // Gauss-Newton steps from the start
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("FuseBeliefs: the solver failed: " + summary.BriefReport());
  }
  result.iterations = static_cast<int>(summary.iterations.size());
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!result.converged) {
    LOG_FIRST_N(WARNING, 10) << "FuseBeliefs: stopped without convergence after "
                             << result.iterations << " iterations: " << summary.BriefReport();
  }

  // P* = (sum_n G_n^T P_n^-1 G_n)^-1 at X*, with S_n G_n from the factor's
  // tangent Jacobians whitened by its square-root information S_n.
  const int dim = x.Dim();
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(dim, dim);
  const std::vector<const double*> solution(parameters.begin(), parameters.end());
  Eigen::VectorXd residual(dim);
  for (const auto& prior : priors) {
    Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(dim, dim);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> blocks;
    std::vector<double*> jacobian_ptrs;
    for (const lie::CompositeState::Block& block : x.blocks()) {
      blocks.emplace_back(dim, block.dim);
    }
    for (auto& block : blocks) jacobian_ptrs.push_back(block.data());
    if (!prior->Evaluate(solution.data(), residual.data(), jacobian_ptrs.data())) {
      throw std::runtime_error("FuseBeliefs: a prior is not finite at the solution");
    }
    for (size_t b = 0; b < blocks.size(); ++b) {
      jacobian.middleCols(x.blocks()[b].offset, x.blocks()[b].dim) = blocks[b];
    }
    const Eigen::MatrixXd whitened = prior->noise().sqrt_information() * jacobian;
    information.noalias() += whitened.transpose() * whitened;
  }
  Eigen::LLT<Eigen::MatrixXd> llt(information);
  if (llt.info() != Eigen::Success) {
    throw std::runtime_error("FuseBeliefs: the fused information is not positive definite");
  }
  Eigen::MatrixXd covariance = llt.solve(Eigen::MatrixXd::Identity(dim, dim));
  covariance = 0.5 * (covariance + covariance.transpose()).eval();
  for (size_t b = 0; b < values.size(); ++b) {
    result.fused.mean.AddValue(x.blocks()[b].key, std::move(values[b]));
  }
  result.fused.covariance = std::move(covariance);
  return result;
}

}  // namespace dclipse::consensus
