#include "filters/batch.h"

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "filters/chi_square.h"

namespace dclipse::filters {

void BatchEstimator::AddVariable(const lie::BlockKey& key, const lie::BlockValue& initial) {
  graph_.AddVariable(key, initial);
}

void BatchEstimator::AddFactor(std::shared_ptr<const factors::Factor> factor) {
  graph_.AddFactor(factor);
  factors_.push_back({std::move(factor), false});
}

void BatchEstimator::AddMeasurement(std::shared_ptr<const factors::Factor> factor) {
  graph_.AddFactor(factor);
  factors_.push_back({std::move(factor), true});
}

std::vector<bool> BatchEstimator::GateFailures(const BatchOptions& options) const {
  const std::vector<double> squared = graph_.WhitenedSquaredResiduals();
  std::vector<bool> fails(factors_.size(), false);
  std::map<int, double> threshold;  // by residual dimension
  for (size_t f = 0; f < factors_.size(); ++f) {
    if (!factors_[f].measurement) continue;
    const int dim = factors_[f].factor->num_residuals();
    auto it = threshold.find(dim);
    if (it == threshold.end()) {
      it = threshold.emplace(dim, ChiSquareQuantile(options.gate_probability, dim)).first;
    }
    fails[f] = squared[f] > it->second;  // false for NaN: not evaluable there
  }
  return fails;
}

BatchResult BatchEstimator::Solve(const BatchOptions& options) {
  BatchResult result;
  static_cast<SolveSummary&>(result) = graph_.Solve(options);
  covariances_.clear();
  if (result.usable && options.gate_probability < 1.0) {
    const std::vector<bool> fails = GateFailures(options);
    long dropped = 0;
    for (size_t f = 0; f < fails.size(); ++f) {
      if (fails[f]) {
        ++result.gated[factors_[f].factor->type() + "/gated"];
        graph_.Drop(f);
        ++dropped;
      }
    }
    if (dropped > 0) static_cast<SolveSummary&>(result) = graph_.Solve(options);
  }
  if (!options.compute_covariances || !result.usable) return result;

  const std::vector<lie::BlockKey> keys =
      options.covariance_keys.empty() ? graph_.Keys() : options.covariance_keys;
  std::vector<std::vector<lie::BlockKey>> each;
  each.reserve(keys.size());
  for (const lie::BlockKey& key : keys) each.push_back({key});
  std::optional<std::vector<Eigen::MatrixXd>> covariances =
      graph_.MarginalCovariances(each, options);
  if (!covariances) return result;
  for (size_t i = 0; i < keys.size(); ++i) {
    covariances_.emplace(keys[i], std::move((*covariances)[i]));
  }
  result.covariances_computed = true;
  return result;
}

const Eigen::MatrixXd& BatchEstimator::Covariance(const lie::BlockKey& key) const {
  const auto it = covariances_.find(key);
  if (it == covariances_.end()) {
    throw std::logic_error("BatchEstimator::Covariance: no covariance for " + lie::ToString(key) +
                           " (solve with compute_covariances first)");
  }
  return it->second;
}

}  // namespace dclipse::filters
