// Shared-state bookkeeping (the paper's section "Distributed Estimators"):
// robot i's full state X_i is itself and its one-hop neighbours; the shared
// state of a pair (i, j) is X_i ∩ X_j (shared neighbours included) and i's
// unique state the rest of X_i; a listener r's overlap with an exchange is
// X_r ∩ (the broadcast robots). Robot sets are ascending robot ids; a
// robot's blocks are every block of the composite state with its id (a
// planar robot has one, an IMU robot its pose and bias).
#ifndef DCLIPSE_CONSENSUS_SHARED_STATE_H_
#define DCLIPSE_CONSENSUS_SHARED_STATE_H_

#include <vector>

#include "lie/composite.h"

namespace dclipse::consensus {

// The ascending intersection of two ascending robot sets.
std::vector<int> Intersect(const std::vector<int>& a, const std::vector<int>& b);

// The split of a full state into the blocks of some robots (S) and the rest
// (U), with their keys in the full state's block order and the index maps
// from the partitions' tangent vectors into the full state's: x_full(s[k])
// is x_S(k), x_full(u[k]) is x_U(k).
struct Partition {
  std::vector<lie::BlockKey> shared_keys;
  std::vector<lie::BlockKey> unique_keys;
  std::vector<int> shared_indices;
  std::vector<int> unique_indices;
};

// Throws std::invalid_argument if a robot of `shared_robots` has no block in
// `full`.
Partition MakePartition(const lie::CompositeState& full, const std::vector<int>& shared_robots);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_SHARED_STATE_H_
