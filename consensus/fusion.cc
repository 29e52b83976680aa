#include "consensus/fusion.h"

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <glog/logging.h>

#include "factors/prior.h"

namespace dclipse::consensus {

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
  std::vector<std::shared_ptr<const factors::Prior>> priors;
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
  filters::FactorGraph graph;
  for (const lie::CompositeState::Block& block : x.blocks()) {
    graph.AddVariable(block.key, block.value);
  }
  for (auto& prior : priors) graph.AddFactor(std::move(prior));
  const filters::SolveSummary summary = graph.Solve(options.solve);
  if (!summary.usable) {
    throw std::runtime_error("FuseBeliefs: the solver failed: " + summary.report);
  }
  FusionResult result;
  result.iterations = summary.iterations;
  result.converged = summary.converged;
  if (!result.converged) {
    LOG_FIRST_N(WARNING, 10) << "FuseBeliefs: stopped without convergence after "
                             << result.iterations << " iterations: " << summary.report;
  }

  const std::vector<lie::BlockKey> keys = x.Keys();
  std::optional<std::vector<Eigen::MatrixXd>> covariance =
      graph.MarginalCovariances({keys}, options.solve);
  if (!covariance) {
    throw std::runtime_error("FuseBeliefs: the fused information is not positive definite");
  }
  for (const lie::BlockKey& key : keys) result.fused.mean.AddValue(key, graph.Value(key));
  // Exactly symmetric, as the EKF's beliefs are, so that CI and
  // reconditioning see one matrix whichever triangle they read.
  const Eigen::MatrixXd& p = covariance->front();
  result.fused.covariance = 0.5 * (p + p.transpose());
  return result;
}

}  // namespace dclipse::consensus
