#include "filters/batch.h"

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace dclipse::filters {

BatchResult BatchEstimator::Solve(const BatchOptions& options) {
  BatchResult result{graph_.Solve(options)};
  covariances_.clear();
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
