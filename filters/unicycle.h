// The planar unicycle on SE(2): a gyro rate omega and a wheel-odometry
// forward speed v, held constant over a step dt (the paper's 2D robots, with
// the local process model f_i of its Eq. (local_odom)):
//
//   X_k = X_{k-1} Exp(dt xi),   xi = [omega, v, 0] + w,
//   w = [w_omega, w_v, w_lat] ~ N(0, Q_u),  Q_u = diag(s_omega^2, s_v^2, s_lat^2),
//
// where w is the input error (true minus measured twist) with per-sample
// standard deviations, and the lateral velocity w_lat (zero for a robot that
// does not slip, the default) enters only through the noise. With right
// perturbations X = X_hat Exp(delta), to first order
//
//   delta_k = A delta_{k-1} + L w,
//   A = Ad(Exp(-dt xi)),   L = dt Jr(dt xi),   Q = L Q_u L^T,
//
// (Exp(dt (xi + w)) = Exp(dt xi) Exp(dt Jr(dt xi) w) to first order).
//
// Contract: the noise's standard deviations must be finite and >= 0; every
// function throws std::invalid_argument, naming the argument, if the input
// or the state is not finite or dt is not finite and > 0.
#ifndef DCLIPSE_FILTERS_UNICYCLE_H_
#define DCLIPSE_FILTERS_UNICYCLE_H_

#include <Eigen/Core>

#include "filters/propagation.h"
#include "lie/composite.h"
#include "lie/se2.h"

namespace dclipse::filters {

// Per-sample (discrete) standard deviations of the unicycle's input errors.
struct UnicycleNoise {
  double gyro_std = 0.0;     // omega, rad/s
  double speed_std = 0.0;    // forward speed v, m/s
  double lateral_std = 0.0;  // lateral velocity, m/s (0: no side slip)
};

class UnicycleModel {
 public:
  using Input = Eigen::Vector2d;  // [omega (rad/s), v (m/s)]
  using Twist = Eigen::Vector3d;  // body twist [omega, v_forward, v_lateral]

  // Throws std::invalid_argument if a standard deviation is negative or not
  // finite.
  explicit UnicycleModel(const UnicycleNoise& noise);

  const UnicycleNoise& noise() const { return noise_; }

  // [omega, v, 0].
  static Twist TwistOf(const Input& u) { return Twist(u(0), u(1), 0.0); }

  // X Exp(dt ([omega, v, 0] + w)), w the input error [w_omega, w_v, w_lat].
  lie::SE2::Element Predict(const lie::SE2::Element& x, const Input& u, double dt,
                            const Eigen::Vector3d& w = Eigen::Vector3d::Zero()) const;

  // A = Ad(Exp(-dt xi)), xi = [omega, v, 0].
  Eigen::Matrix3d StateJacobian(const Input& u, double dt) const;
  // L = dt Jr(dt xi), columns [w_omega, w_v, w_lat].
  Eigen::Matrix3d NoiseJacobian(const Input& u, double dt) const;
  // Q_u = diag(s_omega^2, s_v^2, s_lat^2).
  Eigen::Matrix3d InputCovariance() const;
  // Q = L Q_u L^T.
  Eigen::Matrix3d ProcessNoise(const Input& u, double dt) const;

  // The propagation of block (robot, 0) from x over one step.
  Propagation Propagate(int robot, const lie::SE2::Element& x, const Input& u, double dt) const;
  // The same, reading the SE2 block (robot, 0) of a state (throws if absent
  // or of another group).
  Propagation Propagate(const lie::CompositeState& state, int robot, const Input& u,
                        double dt) const;
  // The same, written into *out and reusing its storage (unchanged when the
  // step is refused).
  void Propagate(int robot, const lie::SE2::Element& x, const Input& u, double dt,
                 Propagation* out) const;
  void Propagate(const lie::CompositeState& state, int robot, const Input& u, double dt,
                 Propagation* out) const;

 private:
  UnicycleNoise noise_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_UNICYCLE_H_
