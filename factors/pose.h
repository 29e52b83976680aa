// PoseTraits<G>: the geometry of a robot pose, for the pose groups
// G in {lie::SE2, lie::SE3, lie::SE23}. One implementation serves every
// measurement factor that reads a position or a body-frame point.
//
// An element X holds the body-to-world rotation C (world = C body) in its
// top-left d x d block, d = kSpaceDim (2 for SE2, 3 for SE3 and SE23), and
// its translations in the columns after it. The position r is the LAST
// translation column: SE2 and SE3 have only that one; SE23 is
// [[C, v, r], [0, I]] with the velocity v first (lie/sek3.h).
//
// Jacobians are d x kDof, with respect to a right perturbation
// X <- X Exp(xi) in the group's tangent ordering (SE2 [phi, x, y],
// SE3 [phi(3); r(3)], SE23 [phi(3); v(3); r(3)]). In every ordering the
// position's tangent entries are the last d, so to first order
//
//   r(X Exp(xi))   = r + C xi_r                  (xi_r = the last d entries)
//   C Exp(xi) l    = C l + C (phi^) l = C l - C l^ phi     (3D)
//                  = C l + phi C J l,  J = [[0, -1], [1, 0]] (2D)
//
// for a body-frame lever arm l.
#ifndef DCLIPSE_FACTORS_POSE_H_
#define DCLIPSE_FACTORS_POSE_H_

#include <type_traits>

#include <Eigen/Core>

#include "lie/lie.h"

namespace dclipse::factors {

template <class G>
struct PoseTraits {
  static_assert(std::is_same_v<G, lie::SE2> || std::is_same_v<G, lie::SE3> ||
                    std::is_same_v<G, lie::SE23>,
                "PoseTraits: G must be lie::SE2, lie::SE3 or lie::SE23");

  static constexpr int kSpaceDim = std::is_same_v<G, lie::SE2> ? 2 : 3;
  static constexpr int kDof = G::kDof;
  // Tangent entries of the rotation: [0, kRotationDof).
  static constexpr int kRotationDof = kSpaceDim == 2 ? 1 : 3;
  // First tangent entry of the position: the last kSpaceDim entries.
  static constexpr int kPositionOffset = kDof - kSpaceDim;
  // Column of the element that holds the position.
  static constexpr int kPositionColumn = G::kMatrixSize - 1;

  using Element = typename G::Element;
  using Vector = Eigen::Matrix<double, kSpaceDim, 1>;
  using RotationMatrix = Eigen::Matrix<double, kSpaceDim, kSpaceDim>;
  // d x kDof, column-major (the factors copy it into their row-major output).
  using PointJacobian = Eigen::Matrix<double, kSpaceDim, kDof>;

  static RotationMatrix Rotation(const Element& x) {
    return x.template topLeftCorner<kSpaceDim, kSpaceDim>();
  }

  static Vector Position(const Element& x) {
    return x.template block<kSpaceDim, 1>(0, kPositionColumn);
  }

  // The velocity of an extended pose (SE23 only): the first translation
  // column.
  template <class H = G>
  static Vector Velocity(const Element& x) {
    static_assert(std::is_same_v<H, lie::SE23>, "PoseTraits::Velocity: only SE23 has a velocity");
    return x.template block<kSpaceDim, 1>(0, kSpaceDim);
  }

  // d Position(X Exp(xi)) / d xi at xi = 0: C in the position columns.
  static PointJacobian PositionJacobian(const Element& x) {
    PointJacobian j = PointJacobian::Zero();
    j.template block<kSpaceDim, kSpaceDim>(0, kPositionOffset) = Rotation(x);
    return j;
  }

  // d (Rotation(X Exp(xi)) l) / d xi at xi = 0 for a body-frame vector l:
  // nonzero in the rotation columns only.
  static PointJacobian RotatedLeverArmJacobian(const Element& x, const Vector& l) {
    PointJacobian j = PointJacobian::Zero();
    if constexpr (kSpaceDim == 2) {
      // d/dphi C(phi0 + phi) l = C J l, with J l = (-l_y, l_x).
      j.col(0) = Rotation(x) * Vector(-l.y(), l.x());
    } else {
      j.template leftCols<3>() = -Rotation(x) * lie::Skew(l);
    }
    return j;
  }

  // The world position of a body-frame point: r + C l.
  static Vector BodyPoint(const Element& x, const Vector& l) {
    return Position(x) + Rotation(x) * l;
  }

  // d BodyPoint(X Exp(xi), l) / d xi at xi = 0.
  static PointJacobian BodyPointJacobian(const Element& x, const Vector& l) {
    PointJacobian j = RotatedLeverArmJacobian(x, l);
    j.template block<kSpaceDim, kSpaceDim>(0, kPositionOffset) = Rotation(x);
    return j;
  }
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_POSE_H_
