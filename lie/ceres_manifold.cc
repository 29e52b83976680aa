#include "lie/ceres_manifold.h"

#include <stdexcept>

namespace dclipse::lie {

namespace {

// Calls f with a value of the fixed-size group of `kind` (a null pointer
// used only for its type); Euclidean blocks are handled by the callers.
template <class F>
auto VisitFixedGroup(GroupKind kind, F&& f) {
  switch (kind) {
    case GroupKind::kSO2:
      return f(static_cast<SO2*>(nullptr));
    case GroupKind::kSE2:
      return f(static_cast<SE2*>(nullptr));
    case GroupKind::kSO3:
      return f(static_cast<SO3*>(nullptr));
    case GroupKind::kSE3:
      return f(static_cast<SE3*>(nullptr));
    case GroupKind::kSE23:
      return f(static_cast<SE23*>(nullptr));
    case GroupKind::kEuclidean:
      break;
  }
  throw std::logic_error("VisitFixedGroup: Euclidean blocks have no fixed group");
}

}  // namespace

std::unique_ptr<ceres::Manifold> MakeManifold(GroupKind kind, int dim) {
  if (kind == GroupKind::kEuclidean) {
    return std::make_unique<ceres::EuclideanManifold<ceres::DYNAMIC>>(dim);
  }
  return VisitFixedGroup(kind, [](auto* group) -> std::unique_ptr<ceres::Manifold> {
    using G = std::remove_pointer_t<decltype(group)>;
    return std::make_unique<LieGroupManifold<G>>();
  });
}

void MinusJacobian(GroupKind kind, const double* x, int dim, double* jacobian) {
  if (kind == GroupKind::kEuclidean) {
    Eigen::Map<RowMajorMatrix>(jacobian, dim, dim).setIdentity();
    return;
  }
  VisitFixedGroup(kind, [x, jacobian](auto* group) {
    using Traits = AmbientTraits<std::remove_pointer_t<decltype(group)>>;
    Eigen::Map<typename Traits::MinusJacobian> out(jacobian);
    out = Traits::MinusJacobianAt(Traits::FromAmbient(x));
  });
}

}  // namespace dclipse::lie
