#include "factors/factor.h"

#include <stdexcept>

#include "factors/jacobian.h"

namespace dclipse::factors {

template <class NewKey>
std::unique_ptr<Factor> Factor::RekeyedBy(const NewKey& new_key) const {
  for (size_t i = 0; i < blocks_.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (new_key(i, blocks_[i].key) == new_key(j, blocks_[j].key)) {
        throw std::invalid_argument(type() + " factor: Rekeyed: blocks " + std::to_string(j) +
                                    " and " + std::to_string(i) + " would both be " +
                                    lie::ToString(new_key(i, blocks_[i].key)));
      }
    }
  }
  std::unique_ptr<Factor> copy = Copy();
  for (size_t i = 0; i < blocks_.size(); ++i) copy->blocks_[i].key = new_key(i, blocks_[i].key);
  return copy;
}

std::unique_ptr<Factor> Factor::Rekeyed(std::vector<lie::BlockKey> keys) const {
  if (keys.size() != blocks_.size()) {
    throw std::invalid_argument(type() + " factor: Rekeyed: " + std::to_string(keys.size()) +
                                " keys for its " + std::to_string(blocks_.size()) + " blocks");
  }
  return RekeyedBy([&](size_t i, const lie::BlockKey&) { return keys[i]; });
}

std::unique_ptr<Factor> Factor::AtStep(int step) const {
  return RekeyedBy([step](size_t, const lie::BlockKey& key) {
    return lie::BlockKey{key.robot, key.part, step};
  });
}

std::optional<WhitenedLinearization> LinearizeWhitened(const Factor& factor,
                                                       double const* const* parameters) {
  const int m = factor.num_residuals();
  std::vector<DynamicRowMajorJacobian> blocks;
  std::vector<double*> block_data;
  blocks.reserve(factor.blocks().size());
  for (const BlockSpec& block : factor.blocks()) {
    block_data.push_back(blocks.emplace_back(m, block.dof).data());
  }
  WhitenedLinearization out;
  out.residual.resize(m);
  if (!factor.Evaluate(parameters, out.residual.data(), block_data.data())) return std::nullopt;
  factor.noise().Whiten(out.residual.data());
  out.jacobians.reserve(blocks.size());
  for (DynamicRowMajorJacobian& block : blocks) {
    factor.noise().WhitenJacobian(block.data(), static_cast<int>(block.cols()));
    out.jacobians.emplace_back(block);
  }
  return out;
}

}  // namespace dclipse::factors
