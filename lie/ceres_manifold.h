// ceres::Manifold for each group of dclipse::lie, with analytic Plus/Minus
// Jacobians and the right perturbation of the rest of the library.
//
// Ambient storage: the group element's matrix in column-major order (Eigen's
// default), so a parameter block is a plain Eigen::Map of G::Element:
//   SO2: 4 doubles, SE2: 9, SO3: 9, SE3: 16, SE23: 25; Euclidean<N>: N.
//
// Plus(x, delta) = X Exp(delta); Minus(y, x) = Log(X^-1 Y).
// PlusJacobian(x) = d vec(X Exp(delta)) / d delta at 0, whose column k is
// vec(X G_k) for the k-th generator G_k = Hat(e_k). MinusJacobian(x) is its
// pseudo-inverse, row k = vec(X^-T G_k)^T / |G_k|_F^2 (the generators are
// Frobenius-orthogonal), which is also the derivative of Minus(., x) at x for
// ambient perturbations: near the identity, where X^-1 Y is when Y is near X,
// Log reads only the algebra part of a not-quite-group matrix to first order.
// (Far from the identity, e.g. SO3::Log's near-pi branch, Log of an off-group
// matrix is not that projection; Ceres only evaluates Minus on the group.)
//
// Cost functions on these manifolds: a residual with tangent-space Jacobian
// J_tangent (w.r.t. the right perturbation of X) reports to Ceres the ambient
// Jacobian
//     J_ambient = J_tangent * MinusJacobian(x),
// so that Ceres' J_ambient * PlusJacobian(x) = J_tangent exactly.
#ifndef DCLIPSE_LIE_CERES_MANIFOLD_H_
#define DCLIPSE_LIE_CERES_MANIFOLD_H_

#include <memory>

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "lie/composite.h"
#include "lie/lie.h"
#include "lie/matrix_checks.h"

namespace dclipse::lie {

template <class G>
struct AmbientTraits {
  static_assert(G::kDof != Eigen::Dynamic, "Ceres manifolds need a fixed-size group");
  static constexpr int kAmbientSize = G::kIsVectorSpace ? G::kDof : G::kMatrixSize * G::kMatrixSize;
  static constexpr int kDof = G::kDof;
  // Ceres Jacobians are row-major; Eigen forbids RowMajor column vectors,
  // whose storage is the same either way.
  using PlusJacobian =
      Eigen::Matrix<double, kAmbientSize, kDof, kDof == 1 ? Eigen::ColMajor : Eigen::RowMajor>;
  using MinusJacobian = Eigen::Matrix<double, kDof, kAmbientSize, Eigen::RowMajor>;
  using AmbientVector = Eigen::Matrix<double, kAmbientSize, 1>;

  static typename G::Element FromAmbient(const double* x) {
    return Eigen::Map<const typename G::Element>(x);
  }
  static void ToAmbient(const typename G::Element& element, double* x) {
    Eigen::Map<typename G::Element> out(x);
    out = element;
  }

  static PlusJacobian PlusJacobianAt(const typename G::Element& x) {
    PlusJacobian j;
    if constexpr (G::kIsVectorSpace) {
      j.setIdentity();
    } else {
      for (int k = 0; k < kDof; ++k) {
        const typename G::Element col = x * G::Hat(G::Tangent::Unit(k));
        j.col(k) = Eigen::Map<const AmbientVector>(col.data());
      }
    }
    return j;
  }

  static MinusJacobian MinusJacobianAt(const typename G::Element& x) {
    MinusJacobian j;
    if constexpr (G::kIsVectorSpace) {
      j.setIdentity();
    } else {
      const typename G::Element x_inv_t = G::Inverse(x).transpose();
      for (int k = 0; k < kDof; ++k) {
        const typename G::Element generator = G::Hat(G::Tangent::Unit(k));
        const typename G::Element row = x_inv_t * generator / generator.squaredNorm();
        j.row(k) = Eigen::Map<const AmbientVector>(row.data()).transpose();
      }
    }
    return j;
  }
};

template <class G>
class LieGroupManifold final : public ceres::Manifold {
 public:
  using Traits = AmbientTraits<G>;

  int AmbientSize() const override { return Traits::kAmbientSize; }
  int TangentSize() const override { return G::kDof; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const typename G::Element result =
        G::Plus(Traits::FromAmbient(x), Eigen::Map<const typename G::Tangent>(delta));
    Traits::ToAmbient(result, x_plus_delta);
    return AllFinite(result);
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<typename Traits::PlusJacobian> out(jacobian);
    out = Traits::PlusJacobianAt(Traits::FromAmbient(x));
    return true;
  }

  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const typename G::Tangent d = G::Minus(Traits::FromAmbient(y), Traits::FromAmbient(x));
    Eigen::Map<typename G::Tangent> out(y_minus_x);
    out = d;
    return AllFinite(d);
  }

  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<typename Traits::MinusJacobian> out(jacobian);
    out = Traits::MinusJacobianAt(Traits::FromAmbient(x));
    return true;
  }
};

using SO2Manifold = LieGroupManifold<SO2>;
using SE2Manifold = LieGroupManifold<SE2>;
using SO3Manifold = LieGroupManifold<SO3>;
using SE3Manifold = LieGroupManifold<SE3>;
using SE23Manifold = LieGroupManifold<SE23>;
template <int N>
using EuclideanManifold = LieGroupManifold<Euclidean<N>>;

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Runtime dispatch for blocks of a CompositeState (or a factor's blocks):
// the manifold of a group (a Euclidean block of `dim` entries gets
// ceres::EuclideanManifold), and its MinusJacobian (dof x ambient,
// row-major) at x, written to `jacobian`.
std::unique_ptr<ceres::Manifold> MakeManifold(GroupKind kind, int dim);
void MinusJacobian(GroupKind kind, const double* x, int dim, double* jacobian);

}  // namespace dclipse::lie

#endif  // DCLIPSE_LIE_CERES_MANIFOLD_H_
