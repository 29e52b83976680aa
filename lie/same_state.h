// Whether two composite states are the same to the last bit of every entry:
// the same layout (keys, groups, sizes, in order) and equal ambient entries
// block by block. What a test or a consistency check asks when one
// computation must reproduce another exactly: a Minus of the two is not
// enough (X (-) X is not exactly 0 on SE_2(3): X^-1 X rounds).
#ifndef DCLIPSE_LIE_SAME_STATE_H_
#define DCLIPSE_LIE_SAME_STATE_H_

#include <algorithm>
#include <cstddef>

#include "lie/composite.h"

namespace dclipse::lie {

inline bool SameState(const CompositeState& a, const CompositeState& b) {
  if (!a.SameLayout(b)) return false;
  for (std::size_t k = 0; k < a.blocks().size(); ++k) {
    const BlockValue& x = a.blocks()[k].value;
    const BlockValue& y = b.blocks()[k].value;
    if (!std::equal(AmbientData(x), AmbientData(x) + AmbientSize(x), AmbientData(y))) {
      return false;
    }
  }
  return true;
}

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_SAME_STATE_H_
