// The interface between motion models and the EKF: a propagation of some
// blocks of a state from time t_p to t_q, expressed as the new block values
// with the Jacobian and process noise of the right-perturbation errors,
//     delta_q = A delta_p + w,  w ~ N(0, Q),
// over the stacked tangents of `keys` (in that order). Process models (own
// inputs) and preintegrated RMIs (a neighbour's motion) both produce one.
#ifndef DCLIPSE_FILTERS_PROPAGATION_H_
#define DCLIPSE_FILTERS_PROPAGATION_H_

#include <variant>
#include <vector>

#include <Eigen/Core>

#include "lie/composite.h"

namespace dclipse::filters {

// The models write a propagation into an existing one too (their overloads
// taking Propagation*), reusing its storage: an estimator that keeps one
// for its steps allocates nothing per step once the sizes are reached.
struct Propagation {
  std::vector<lie::BlockKey> keys;
  std::vector<lie::BlockValue> values;  // new value of each key, same order
  Eigen::MatrixXd jacobian;             // A, dim x dim over the stacked tangents
  Eigen::MatrixXd noise;                // Q, dim x dim, symmetric PSD
};

// Sets a propagation's value to a G element, in place when it already holds
// one (a refilled Propagation then does not allocate for a vector block).
template <class G, class Element>
void SetValueInPlace(const Element& element, lie::BlockValue* value) {
  if (auto* held = std::get_if<lie::GroupValue<G>>(value)) {
    held->element = element;
  } else {
    *value = lie::GroupValue<G>{typename G::Element(element)};
  }
}

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_PROPAGATION_H_
