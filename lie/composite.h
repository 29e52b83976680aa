// A runtime composite Lie group state: an ordered list of blocks, each keyed by
// (robot id, part) and holding an element of SO2, SE2, SO3, SE3, SE23 or a
// Euclidean vector of any size. Group operations act blockwise:
//
//   (X_1 .. X_n) (+) [xi_1; ..; xi_n] = (X_1 (+) xi_1, .., X_n (+) xi_n)
//   (Y_1 .. Y_n) (-) (X_1 .. X_n)     = [Y_1 (-) X_1; ..; Y_n (-) X_n]
//
// and Jr/JrInv are block diagonal. The tangent vector stacks the blocks in
// list order; Offset() gives each block's first index. This is a robot's
// full state (itself and its neighbours) and, through Subset(), the shared
// state of a pair.
//
// Contract: keys are unique; every operation that takes a second state or a
// tangent vector checks its layout and throws std::invalid_argument with the
// offending key or size otherwise.
#ifndef DCLIPSE_LIE_COMPOSITE_H_
#define DCLIPSE_LIE_COMPOSITE_H_

#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "lie/lie.h"

namespace dclipse::lie {

// Identifies a block: which robot it belongs to, which of that robot's
// blocks it is (part 0: its pose or extended pose, part 1: its IMU bias, ...)
// and which instant of that block: 0 in a filter's current state, the key
// frame's index in a batch or sliding-window problem. Keys order by robot,
// then part, then step, so a robot's trajectory of one block is contiguous.
struct BlockKey {
  int robot = 0;
  int part = 0;
  int step = 0;

  friend bool operator==(const BlockKey& a, const BlockKey& b) {
    return a.robot == b.robot && a.part == b.part && a.step == b.step;
  }
  friend bool operator!=(const BlockKey& a, const BlockKey& b) { return !(a == b); }
  friend bool operator<(const BlockKey& a, const BlockKey& b) {
    if (a.robot != b.robot) return a.robot < b.robot;
    if (a.part != b.part) return a.part < b.part;
    return a.step < b.step;
  }
};

// "(robot 1, part 0)", or "(robot 1, part 0, step 7)" for a nonzero step.
std::string ToString(const BlockKey& key);

// A group element tagged with its group, so that groups with the same matrix
// type (SE2 and SO3) stay distinct.
template <class G>
struct GroupValue {
  using Group = G;
  typename G::Element element;
};

using BlockValue = std::variant<GroupValue<SO2>, GroupValue<SE2>, GroupValue<SO3>, GroupValue<SE3>,
                                GroupValue<SE23>, GroupValue<EuclideanX>>;

// The group of a block, in the order of BlockValue's alternatives.
enum class GroupKind { kSO2 = 0, kSE2, kSO3, kSE3, kSE23, kEuclidean };

template <class G>
constexpr GroupKind KindOf() {
  if constexpr (std::is_same_v<G, SO2>) return GroupKind::kSO2;
  if constexpr (std::is_same_v<G, SE2>) return GroupKind::kSE2;
  if constexpr (std::is_same_v<G, SO3>) return GroupKind::kSO3;
  if constexpr (std::is_same_v<G, SE3>) return GroupKind::kSE3;
  if constexpr (std::is_same_v<G, SE23>) return GroupKind::kSE23;
  static_assert(std::is_same_v<G, SE2> || std::is_same_v<G, SO2> || std::is_same_v<G, SO3> ||
                    std::is_same_v<G, SE3> || std::is_same_v<G, SE23> || G::kIsVectorSpace,
                "not a composite block group");
  return GroupKind::kEuclidean;
}

inline GroupKind KindOf(const BlockValue& value) { return static_cast<GroupKind>(value.index()); }

// Where a block's element lives in ambient storage (lie/ceres_manifold.h):
// Eigen's column-major matrix data, or the vector's entries.
const double* AmbientData(const BlockValue& value);
double* MutableAmbientData(BlockValue& value);
// Ambient size of a block value (matrix entries, or the vector's length).
int AmbientSize(const BlockValue& value);

class CompositeState {
 public:
  struct Block {
    BlockKey key;
    BlockValue value;
    int offset = 0;  // first index in the stacked tangent vector
    int dim = 0;     // tangent dimension
  };

  CompositeState() = default;

  // Appends a block; throws if the key is already present.
  template <class G>
  void Add(const BlockKey& key, const typename G::Element& element) {
    AddValue(key, BlockValue(GroupValue<G>{element}));
  }
  void AddValue(const BlockKey& key, BlockValue value);

  // Removes a block; throws if absent. Later blocks' offsets shift down.
  void Remove(const BlockKey& key);

  bool Contains(const BlockKey& key) const { return FindIndex(key) >= 0; }
  int NumBlocks() const { return static_cast<int>(blocks_.size()); }
  int Dim() const { return dim_; }
  const std::vector<Block>& blocks() const { return blocks_; }
  std::vector<BlockKey> Keys() const;
  // The distinct robot ids, in block order.
  std::vector<int> Robots() const;

  const Block& GetBlock(const BlockKey& key) const;
  int Offset(const BlockKey& key) const { return GetBlock(key).offset; }
  int BlockDim(const BlockKey& key) const { return GetBlock(key).dim; }

  // The element of a block; throws if absent or of another group.
  template <class G>
  const typename G::Element& Get(const BlockKey& key) const {
    const auto* v = std::get_if<GroupValue<G>>(&GetBlock(key).value);
    if (v == nullptr) ThrowWrongGroup(key, G::kName);
    return v->element;
  }
  template <class G>
  void Set(const BlockKey& key, const typename G::Element& element) {
    Block& block = blocks_[static_cast<size_t>(IndexOrThrow(key))];
    auto* v = std::get_if<GroupValue<G>>(&block.value);
    if (v == nullptr) ThrowWrongGroup(key, G::kName);
    if (element.size() != v->element.size()) ThrowWrongGroup(key, G::kName);
    v->element = element;
  }

  // Set for a value of any group: throws as Set<G> if the block is of
  // another group or size.
  void SetValue(const BlockKey& key, const BlockValue& value) {
    std::visit(
        [&](const auto& v) {
          using G = typename std::decay_t<decltype(v)>::Group;
          Set<G>(key, v.element);
        },
        value);
  }

  // Blockwise X (+) xi and X (-) Y (this minus `other`, which must have the
  // same keys, groups and sizes in the same order).
  void PlusInPlace(const Eigen::VectorXd& xi);
  CompositeState Plus(const Eigen::VectorXd& xi) const;
  Eigen::VectorXd Minus(const CompositeState& other) const;

  // Block-diagonal Jacobians of this layout at the stacked tangent xi.
  Eigen::MatrixXd Jr(const Eigen::VectorXd& xi) const;
  Eigen::MatrixXd JrInv(const Eigen::VectorXd& xi) const;

  // The blocks with the given keys, in the order given; throws if any is
  // absent or repeated.
  CompositeState Subset(const std::vector<BlockKey>& keys) const;
  // All blocks of the given robots, in this state's order.
  CompositeState SubsetByRobots(const std::vector<int>& robots) const;

  // Indices into this state's tangent vector of the given blocks, stacked in
  // the order given: the map from the full state to a partition.
  std::vector<int> TangentIndices(const std::vector<BlockKey>& keys) const;

  // True if `other` has the same keys, groups and block sizes in order.
  bool SameLayout(const CompositeState& other) const;

  // Re-projects every block onto its group (after long chains of products).
  void Project();

 private:
  int FindIndex(const BlockKey& key) const;
  int IndexOrThrow(const BlockKey& key) const;
  Eigen::MatrixXd BlockDiagonalJacobian(const Eigen::VectorXd& xi, bool inverse) const;
  void CheckTangentSize(const Eigen::VectorXd& xi, const char* what) const;
  [[noreturn]] void ThrowWrongGroup(const BlockKey& key, const char* group) const;
  void RecomputeOffsets();

  std::vector<Block> blocks_;
  int dim_ = 0;
};

// Name of a group ("SE2", "Euclidean", ...), and of the group a block holds.
const char* GroupName(GroupKind kind);
const char* GroupName(const BlockValue& value);
// Tangent dimension of a block value.
int TangentDim(const BlockValue& value);
// A block of the group with every ambient entry 0 (`size` entries for a
// Euclidean block), to be filled through MutableAmbientData.
BlockValue BlankValue(GroupKind kind, long size);

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_COMPOSITE_H_
