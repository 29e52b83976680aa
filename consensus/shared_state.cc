#include "consensus/shared_state.h"

#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

namespace dclipse::consensus {

std::vector<int> Intersect(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> both;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  return both;
}

Partition MakePartition(const lie::CompositeState& full, const std::vector<int>& shared_robots) {
  Partition partition;
  std::vector<bool> found(shared_robots.size(), false);
  for (const lie::CompositeState::Block& block : full.blocks()) {
    const auto it = std::find(shared_robots.begin(), shared_robots.end(), block.key.robot);
    const bool shared = it != shared_robots.end();
    if (shared) found[it - shared_robots.begin()] = true;
    (shared ? partition.shared_keys : partition.unique_keys).push_back(block.key);
    std::vector<int>& indices = shared ? partition.shared_indices : partition.unique_indices;
    for (int k = 0; k < block.dim; ++k) indices.push_back(block.offset + k);
  }
  for (size_t k = 0; k < shared_robots.size(); ++k) {
    if (!found[k]) {
      throw std::invalid_argument("MakePartition: robot " + std::to_string(shared_robots[k]) +
                                  " has no block in the full state");
    }
  }
  return partition;
}

}  // namespace dclipse::consensus
