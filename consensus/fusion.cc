#include "consensus/fusion.h"

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "factors/prior.h"

namespace dclipse::consensus {
namespace {

using Priors = std::vector<std::shared_ptr<const factors::Prior>>;

// A relative cost increase of a Gauss-Newton step up to this is rounding
// (the cost's own is 1e-16 to 1e-14 relative); a step that increases the
// cost by more is not taken by the direct path.
constexpr double kCostResolution = 1e-12;

// The fused problem linearized at X: cost 1/2 sum_n |r_n|^2_{P_n^-1},
// gradient g and the Cholesky factor of the Gauss-Newton information H
// (fusion.h), from the priors' whitened residuals and Jacobians.
struct Linearization {
  double cost = 0.0;
  Eigen::VectorXd gradient;
  Eigen::LLT<Eigen::MatrixXd> information;
};

// Empty if a residual is not finite at x.
std::optional<Linearization> Linearize(const Priors& priors, const lie::CompositeState& x) {
  std::vector<const double*> parameters;
  for (const lie::CompositeState::Block& block : x.blocks()) {
    parameters.push_back(lie::AmbientData(block.value));
  }
  const int dim = x.Dim();
  Linearization out;
  out.gradient = Eigen::VectorXd::Zero(dim);
  Eigen::MatrixXd information = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::MatrixXd jacobian(dim, dim);  // S_n G_n; a prior's blocks are x's
  for (const auto& prior : priors) {
    const std::optional<factors::WhitenedLinearization> linearization =
        factors::LinearizeWhitened(*prior, parameters.data());
    if (!linearization) return std::nullopt;
    for (size_t i = 0; i < x.blocks().size(); ++i) {
      const lie::CompositeState::Block& block = x.blocks()[i];
      jacobian.middleCols(block.offset, block.dim) = linearization->jacobians[i];
    }
    out.cost += 0.5 * linearization->residual.squaredNorm();
    out.gradient.noalias() += jacobian.transpose() * linearization->residual;
    information.noalias() += jacobian.transpose() * jacobian;
  }
  out.information.compute(information);
  return out;
}

// |X|: the norm of the blocks' ambient entries, as Ceres' parameter
// tolerance reads it.
double AmbientNorm(const lie::CompositeState& x) {
  double squared = 0.0;
  for (const lie::CompositeState::Block& block : x.blocks()) {
    squared += Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(block.value),
                                                 lie::AmbientSize(block.value))
                   .squaredNorm();
  }
  return std::sqrt(squared);
}

// Exactly symmetric, as the EKF's beliefs are, so that CI and
// reconditioning see one matrix whichever triangle they read.
Eigen::MatrixXd Symmetric(const Eigen::MatrixXd& p) { return 0.5 * (p + p.transpose()); }

// The direct path (fusion.h): Gauss-Newton from x; empty wherever the
// problem is the Ceres path's.
std::optional<FusionResult> FuseDirect(const Priors& priors, lie::CompositeState x,
                                       const filters::SolveOptions& options) {
  std::optional<Linearization> current = Linearize(priors, x);
  if (!current) return std::nullopt;
  int iterations = 1;
  for (;; ++iterations) {
    if (current->information.info() != Eigen::Success ||
        !(current->information.rcond() >= filters::kMinReciprocalCondition)) {
      return std::nullopt;
    }
    if (current->gradient.lpNorm<Eigen::Infinity>() <= options.gradient_tolerance) break;
    if (iterations > options.max_iterations) return std::nullopt;
    const Eigen::VectorXd step = -current->information.solve(current->gradient);
    const double tolerance = options.parameter_tolerance;
    if (step.norm() <= tolerance * (AmbientNorm(x) + tolerance)) break;
    lie::CompositeState candidate = x.Plus(step);
    std::optional<Linearization> next = Linearize(priors, candidate);
    if (!next) return std::nullopt;
    if (next->cost > current->cost) {
      // At the cost's resolution the Gauss-Newton step stops descending:
      // Ceres rejects it too and shrinks its trust region until a step
      // tolerance stops it. A real ascent is the trust region's business.
      if (next->cost - current->cost <= kCostResolution * current->cost) break;
      return std::nullopt;
    }
    if (current->cost - next->cost <= options.function_tolerance * current->cost) break;
    x = std::move(candidate);
    current = std::move(next);
  }
  const int dim = x.Dim();
  FusionResult result;
  result.iterations = iterations;
  result.converged = true;
  result.fused.covariance =
      Symmetric(current->information.solve(Eigen::MatrixXd::Identity(dim, dim)));
  result.fused.mean = std::move(x);
  return result;
}

// The general path (fusion.h): the factor graph, solved by Ceres from x.
FusionResult FuseWithCeres(Priors priors, const lie::CompositeState& x,
                           const filters::SolveOptions& options) {
  filters::FactorGraph graph;
  for (const lie::CompositeState::Block& block : x.blocks()) {
    graph.AddVariable(block.key, block.value);
  }
  for (auto& prior : priors) graph.AddFactor(std::move(prior));
  const filters::SolveSummary summary = graph.Solve(options);
  if (!summary.usable) {
    throw std::runtime_error("FuseBeliefs: the solver failed: " + summary.report);
  }
  FusionResult result;
  result.iterations = summary.iterations;
  result.rejected_steps = summary.rejected_steps;
  result.converged = summary.converged;
  if (!result.converged) {
    LOG_FIRST_N(WARNING, 10) << "FuseBeliefs: stopped without convergence after "
                             << result.iterations << " iterations: " << summary.report;
  }

  const std::vector<lie::BlockKey> keys = x.Keys();
  std::optional<std::vector<Eigen::MatrixXd>> covariance =
      graph.MarginalCovariances({keys}, options);
  if (!covariance) {
    throw std::runtime_error("FuseBeliefs: the fused information is not positive definite");
  }
  for (const lie::BlockKey& key : keys) result.fused.mean.AddValue(key, graph.Value(key));
  result.fused.covariance = Symmetric(covariance->front());
  return result;
}

}  // namespace

filters::SolveOptions FusionSolveOptions() {
  filters::SolveOptions options;
  options.linear_algebra = filters::LinearAlgebra::kDense;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  return options;
}

FusionResult FuseBeliefs(const std::vector<filters::Belief>& beliefs,
                         const FusionOptions& options) {
  if (beliefs.empty()) throw std::invalid_argument("FuseBeliefs: no belief to fuse");
  const lie::CompositeState& first = beliefs.front().mean;
  Priors priors;
  for (size_t n = 0; n < beliefs.size(); ++n) {
    if (!beliefs[n].mean.SameLayout(first)) {
      throw std::invalid_argument("FuseBeliefs: belief " + std::to_string(n) +
                                  " is over other blocks than belief 0");
    }
    // The Prior checks the covariance (size, finite, symmetric, SPD).
    priors.push_back(std::make_shared<factors::Prior>(beliefs[n].mean, beliefs[n].covariance));
  }

  lie::CompositeState x = first;
  if (beliefs.size() > 1) {
    x = first.Plus(options.initialization_alpha * beliefs[1].mean.Minus(first));
  }
  if (options.solver == FusionSolver::kDirect) {
    if (std::optional<FusionResult> direct = FuseDirect(priors, x, options.solve)) {
      return std::move(*direct);
    }
  }
  return FuseWithCeres(std::move(priors), x, options.solve);
}

}  // namespace dclipse::consensus
