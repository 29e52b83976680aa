#include "lie/composite.h"

#include <algorithm>
#include <array>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace dclipse::lie {

namespace {

template <class V>
using GroupOf = typename std::decay_t<V>::Group;

template <class G>
int DimOf(const typename G::Element& element) {
  if constexpr (G::kDof == Eigen::Dynamic) {
    return static_cast<int>(element.size());
  } else {
    return G::kDof;
  }
}

// The block's slice of a stacked tangent vector, as the group's own type.
template <class G>
typename G::Tangent TangentSlice(const Eigen::VectorXd& xi, int offset, int dim) {
  if constexpr (G::kDof == Eigen::Dynamic) {
    return xi.segment(offset, dim);
  } else {
    return Eigen::Map<const typename G::Tangent>(xi.data() + offset);
  }
}

// The groups' names in the order of BlockValue's alternatives.
template <size_t... I>
constexpr std::array<const char*, sizeof...(I)> GroupNames(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, BlockValue>::Group::kName...};
}

}  // namespace

std::string ToString(const BlockKey& key) {
  const std::string step = key.step != 0 ? ", step " + std::to_string(key.step) : "";
  return "(robot " + std::to_string(key.robot) + ", part " + std::to_string(key.part) + step + ")";
}

const char* GroupName(GroupKind kind) {
  // BlockValue's alternatives are in GroupKind's order (KindOf).
  static constexpr auto kNames =
      GroupNames(std::make_index_sequence<std::variant_size_v<BlockValue>>());
  const auto index = static_cast<size_t>(kind);
  return index < kNames.size() ? kNames[index] : "unknown group";
}

const char* GroupName(const BlockValue& value) { return GroupName(KindOf(value)); }

int TangentDim(const BlockValue& value) {
  return std::visit([](const auto& v) { return DimOf<GroupOf<decltype(v)>>(v.element); }, value);
}

const double* AmbientData(const BlockValue& value) {
  return std::visit([](const auto& v) { return v.element.data(); }, value);
}

double* MutableAmbientData(BlockValue& value) {
  return std::visit([](auto& v) { return v.element.data(); }, value);
}

int AmbientSize(const BlockValue& value) {
  return std::visit([](const auto& v) { return static_cast<int>(v.element.size()); }, value);
}

void CompositeState::AddValue(const BlockKey& key, BlockValue value) {
  if (Contains(key)) {
    throw std::invalid_argument("CompositeState::Add: block " + ToString(key) +
                                " is already present");
  }
  Block block{key, std::move(value), dim_, 0};
  block.dim = TangentDim(block.value);
  dim_ += block.dim;
  blocks_.push_back(std::move(block));
}

void CompositeState::Remove(const BlockKey& key) {
  blocks_.erase(blocks_.begin() + IndexOrThrow(key));
  RecomputeOffsets();
}

std::vector<BlockKey> CompositeState::Keys() const {
  std::vector<BlockKey> keys;
  keys.reserve(blocks_.size());
  for (const Block& b : blocks_) keys.push_back(b.key);
  return keys;
}

std::vector<int> CompositeState::Robots() const {
  std::vector<int> robots;
  for (const Block& b : blocks_) {
    if (std::find(robots.begin(), robots.end(), b.key.robot) == robots.end()) {
      robots.push_back(b.key.robot);
    }
  }
  return robots;
}

const CompositeState::Block& CompositeState::GetBlock(const BlockKey& key) const {
  return blocks_[static_cast<size_t>(IndexOrThrow(key))];
}

void CompositeState::PlusInPlace(const Eigen::VectorXd& xi) {
  CheckTangentSize(xi, "Plus");
  for (Block& b : blocks_) {
    std::visit(
        [&](auto& v) {
          using G = GroupOf<decltype(v)>;
          if constexpr (G::kDof == Eigen::Dynamic) {
            // A vector block: X (+) xi = X + xi, in place rather than through
            // a sliced copy and a new vector.
            v.element += xi.segment(b.offset, b.dim);
          } else {
            v.element = G::Plus(v.element, TangentSlice<G>(xi, b.offset, b.dim));
          }
        },
        b.value);
  }
}

CompositeState CompositeState::Plus(const Eigen::VectorXd& xi) const {
  CompositeState out = *this;
  out.PlusInPlace(xi);
  return out;
}

Eigen::VectorXd CompositeState::Minus(const CompositeState& other) const {
  if (!SameLayout(other)) {
    throw std::invalid_argument("CompositeState::Minus: the two states have different layouts");
  }
  Eigen::VectorXd out(dim_);
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    std::visit(
        [&](const auto& v) {
          using V = std::decay_t<decltype(v)>;
          using G = typename V::Group;
          const auto& x = std::get<V>(other.blocks_[i].value).element;
          out.segment(b.offset, b.dim) = G::Minus(v.element, x);
        },
        b.value);
  }
  return out;
}

Eigen::MatrixXd CompositeState::Jr(const Eigen::VectorXd& xi) const {
  return BlockDiagonalJacobian(xi, /*inverse=*/false);
}

Eigen::MatrixXd CompositeState::JrInv(const Eigen::VectorXd& xi) const {
  return BlockDiagonalJacobian(xi, /*inverse=*/true);
}

Eigen::MatrixXd CompositeState::BlockDiagonalJacobian(const Eigen::VectorXd& xi,
                                                      bool inverse) const {
  CheckTangentSize(xi, inverse ? "JrInv" : "Jr");
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(dim_, dim_);
  for (const Block& b : blocks_) {
    std::visit(
        [&](const auto& v) {
          using G = GroupOf<decltype(v)>;
          const typename G::Tangent d = TangentSlice<G>(xi, b.offset, b.dim);
          j.block(b.offset, b.offset, b.dim, b.dim) = inverse ? G::JrInv(d) : G::Jr(d);
        },
        b.value);
  }
  return j;
}

CompositeState CompositeState::Subset(const std::vector<BlockKey>& keys) const {
  CompositeState out;
  for (const BlockKey& key : keys) {
    if (out.Contains(key)) {
      throw std::invalid_argument("CompositeState::Subset: block " + ToString(key) +
                                  " is requested twice");
    }
    out.AddValue(key, GetBlock(key).value);
  }
  return out;
}

CompositeState CompositeState::SubsetByRobots(const std::vector<int>& robots) const {
  for (int robot : robots) {
    const bool present = std::any_of(blocks_.begin(), blocks_.end(),
                                     [&](const Block& b) { return b.key.robot == robot; });
    if (!present) {
      throw std::invalid_argument("CompositeState::SubsetByRobots: no block of robot " +
                                  std::to_string(robot));
    }
  }
  CompositeState out;
  for (const Block& b : blocks_) {
    if (std::find(robots.begin(), robots.end(), b.key.robot) != robots.end()) {
      out.AddValue(b.key, b.value);
    }
  }
  return out;
}

std::vector<int> CompositeState::TangentIndices(const std::vector<BlockKey>& keys) const {
  std::vector<int> indices;
  for (const BlockKey& key : keys) {
    const Block& b = GetBlock(key);
    for (int k = 0; k < b.dim; ++k) indices.push_back(b.offset + k);
  }
  return indices;
}

bool CompositeState::SameLayout(const CompositeState& other) const {
  if (blocks_.size() != other.blocks_.size()) return false;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& a = blocks_[i];
    const Block& b = other.blocks_[i];
    if (a.key != b.key || a.value.index() != b.value.index() || a.dim != b.dim) return false;
  }
  return true;
}

void CompositeState::Project() {
  for (Block& b : blocks_) {
    std::visit([](auto& v) { v.element = GroupOf<decltype(v)>::Project(v.element); }, b.value);
  }
}

int CompositeState::FindIndex(const BlockKey& key) const {
  for (size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].key == key) return static_cast<int>(i);
  }
  return -1;
}

int CompositeState::IndexOrThrow(const BlockKey& key) const {
  const int index = FindIndex(key);
  if (index < 0) {
    throw std::invalid_argument("CompositeState: no block " + ToString(key));
  }
  return index;
}

void CompositeState::CheckTangentSize(const Eigen::VectorXd& xi, const char* what) const {
  if (xi.size() != dim_) {
    throw std::invalid_argument(std::string("CompositeState::") + what + ": tangent vector has " +
                                std::to_string(xi.size()) + " entries, the state has dimension " +
                                std::to_string(dim_));
  }
}

void CompositeState::ThrowWrongGroup(const BlockKey& key, const char* group) const {
  throw std::invalid_argument("CompositeState: block " + ToString(key) + " holds " +
                              GroupName(GetBlock(key).value) + ", not " + group +
                              " (or has another size)");
}

void CompositeState::RecomputeOffsets() {
  dim_ = 0;
  for (Block& b : blocks_) {
    b.offset = dim_;
    dim_ += b.dim;
  }
}

BlockValue BlankValue(GroupKind kind, long size) {
  switch (kind) {
    case GroupKind::kSO2:
      return GroupValue<SO2>{SO2::Element::Zero()};
    case GroupKind::kSE2:
      return GroupValue<SE2>{SE2::Element::Zero()};
    case GroupKind::kSO3:
      return GroupValue<SO3>{SO3::Element::Zero()};
    case GroupKind::kSE3:
      return GroupValue<SE3>{SE3::Element::Zero()};
    case GroupKind::kSE23:
      return GroupValue<SE23>{SE23::Element::Zero()};
    case GroupKind::kEuclidean:
      break;
  }
  return GroupValue<EuclideanX>{Eigen::VectorXd::Zero(size)};
}

}  // namespace dclipse::lie
