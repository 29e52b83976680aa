// Relative motion increments (RMIs) and the factors that tie two states of the
// same robot together through one: the preintegrated process model of the
// paper, Eq. (neigh_odom),
//
//   X_q = f_pq(X_p, Delta X_pq) (+) w_pq,   w_pq ~ N(0, Q_pq).
//
// The RMI types live here, with the factor whose measurement they are, so that
// dclipse::factors does not depend on dclipse::filters; the preintegrators that
// produce them and the EKF propagation that consumes them are in
// filters/preintegration.h (which re-exports the types as filters::Se2Rmi and
// filters::ImuRmi).
//
// Both factors compare a block with its prediction by the RMI, as
//
//   r = Log(X_hat_q^-1 X_q),  Y = X_hat_q^-1 X_q,
//   dr/dxi_q = JrInv(r),  dr/dxi_hat = -JrInv(r) Ad(Y^-1),
//
// and chain dr/dxi_hat with the prediction's own Jacobians: the RMI's
// Predict/StateJacobian (PredictPose/PoseJacobian/CorrectedBiasJacobian),
// which the EKF's propagation of a neighbour (filters/preintegration.h)
// uses too, so that the RMI's application is written and derived once.
//
// SE(2) (wheel odometry + gyro, filters/unicycle.h):
//   f_pq(X_p) = X_p Delta X_pq,   dX_hat_q/dxi_p = Ad(Delta^-1),
//   r = Log((X_p Delta)^-1 X_q) ~ N(0, Q_pq),
//   dr/dxi_p = -JrInv(r) Ad(Y^-1) Ad(Delta^-1) (= -JrInv(r) Ad(X_q^-1 X_p)),
//   dr/dxi_q = JrInv(r).
//
// SE_2(3) with IMU biases (filters/imu.h). The discrete IMU kinematics
// T_k = G_{k-1} T_{k-1} U_{k-1} (navlie's IMUKinematics) compose over [p, q]
// into T_q = G(dt_pq) T_p U_pq with U_pq = prod_k U_k. Both G and U live in the
// Galilean group, whose 5x5 matrices [[C, v, r], [0, 1, tau], [0, 0, 1]] carry
// a time entry tau; they are stored here as the SE_2(3) element with tau
// removed, U = D(tau) Delta with D(tau) = [[I, 0, 0], [0, 1, tau], [0, 0, 1]].
// ImuCompose below is then
//
//   ImuCompose(T, Delta, tau, g) = G(tau) T D(tau) Delta:
//     C' = C dC,  v' = v + g tau + C dv,  r' = r + v tau + g tau^2 / 2 + C dr,
//
// (with g = 0 it composes two increments), and a right perturbation of T
// maps to
//
//   T' Exp(Phi xi),   Phi = Ad(Delta^-1) Gamma(tau),
//   Gamma(tau) = [[I, 0, 0], [0, I, 0], [0, tau I, I]]   (tangent [phi; v; r]),
//
// because D(tau)^-1 Exp(xi) D(tau) = Exp(Gamma(tau) xi).
//
// An IMU RMI holds Delta_pq preintegrated at the bias b_bar, its Jacobian
// H = dDelta/db (right perturbation of Delta, Euclidean b), and the 15x15
// covariance Q_pq of [delta Delta (9); b_q - b_p (6)]. First-order bias
// correction (Forster et al. 2017, on SE_2(3)):
//
//   Delta(b) = Delta_pq Exp(H (b - b_bar)),
//   T_q = ImuCompose(T_p, Delta(b_p), dt_pq, g),   b_q = b_p,
//
// and, with x = H (b_p - b_bar),
//   dT_q/dxi_Tp = Ad(Delta(b_p)^-1) Gamma(dt_pq),   dT_q/db_p = Jr(x) H.
//
// The IMU factor (ImuRelativeMotion) is over (T_p, b_p, T_q):
//   r = Log(T_hat_q^-1 T_q),  T_hat_q = ImuCompose(T_p, Delta(b_p), dt_pq, g),
//   dr/dxi_Tp = -JrInv(r) Ad(Y^-1) Phi,  dr/db_p = -JrInv(r) Ad(Y^-1) Jr(x) H,
//   dr/dxi_Tq = JrInv(r),   Y = T_hat_q^-1 T_q,
// with noise the 9x9 navigation block of Q_pq. The bias evolution b_q - b_p
// (the 6x6 bias block of Q_pq) is a separate bias random-walk factor; the
// cross-covariance between the two blocks is dropped there.
//
// Contract: constructors throw std::invalid_argument if the RMI has
// non-finite entries, a negative or non-finite duration, or a covariance that
// is not symmetric positive definite (through NoiseModel), or if the keys of
// the blocks coincide. Evaluate returns false only if the residual is not
// finite.
#ifndef DCLIPSE_FACTORS_RELATIVE_MOTION_H_
#define DCLIPSE_FACTORS_RELATIVE_MOTION_H_

#include <Eigen/Core>

#include "factors/factor.h"
#include "lie/lie.h"

namespace dclipse::factors {

// Standard gravity, m/s^2; the IMU models' default is [0, 0, -kStandardGravity].
inline constexpr double kStandardGravity = 9.80665;
inline Eigen::Vector3d DefaultGravity() { return Eigen::Vector3d(0.0, 0.0, -kStandardGravity); }

// An RMI of a robot whose state is a planar pose: X_q = X_p Delta Exp(w),
// w ~ N(0, covariance), over [start_time, start_time + duration].
struct Se2Rmi {
  lie::SE2::Element delta = lie::SE2::Identity();        // Delta X_pq
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // Q_pq, tangent [phi, x, y]
  double start_time = 0.0;                               // t_p, s
  double duration = 0.0;                                 // t_q - t_p, s

  double end_time() const { return start_time + duration; }
  // X_p Delta.
  lie::SE2::Element Predict(const lie::SE2::Element& x_p) const { return x_p * delta; }
  // dPredict/dxi_p = Ad(Delta^-1).
  Eigen::Matrix3d StateJacobian() const;
};

// An RMI of an IMU robot with state (T in SE_2(3), b = [gyro; accel] bias).
struct ImuRmi {
  using Bias = Eigen::Matrix<double, 6, 1>;
  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  using BiasJacobian = Eigen::Matrix<double, 9, 6>;

  lie::SE23::Element delta = lie::SE23::Identity();   // Delta_pq at `bias` (no time entry)
  Matrix15 covariance = Matrix15::Zero();             // Q_pq over [delta Delta (9); b_q - b_p (6)]
  BiasJacobian bias_jacobian = BiasJacobian::Zero();  // H = dDelta/db
  Bias bias = Bias::Zero();                           // b_bar, the linearization bias
  Eigen::Vector3d gravity = DefaultGravity();         // g in the world frame
  double start_time = 0.0;                            // t_p, s
  double duration = 0.0;                              // t_q - t_p, s

  double end_time() const { return start_time + duration; }
  // Delta(b) = Delta Exp(H (b - b_bar)).
  lie::SE23::Element CorrectedDelta(const Bias& b) const;
  // T_q = ImuCompose(T_p, Delta(b_p), duration, gravity).
  lie::SE23::Element PredictPose(const lie::SE23::Element& t_p, const Bias& b_p) const;
  // dT_q/dxi_Tp = Ad(Delta(b_p)^-1) Gamma(duration).
  Matrix9 PoseJacobian(const Bias& b_p) const;
  // dT_q/db_p = Jr(H (b_p - b_bar)) H.
  BiasJacobian CorrectedBiasJacobian(const Bias& b_p) const;
};

// G(tau) T D(tau) Delta, see the file comment.
lie::SE23::Element ImuCompose(const lie::SE23::Element& t, const lie::SE23::Element& delta,
                              double tau, const Eigen::Vector3d& gravity);
// Ad(Delta^-1) Gamma(tau): the Jacobian of ImuCompose w.r.t. a right
// perturbation of T (that w.r.t. a right perturbation of Delta is I).
Eigen::Matrix<double, 9, 9> ImuComposeJacobian(const lie::SE23::Element& delta, double tau);

// Between two planar poses of one robot (the keys name the two time instants'
// blocks, e.g. in a batch problem). Blocks: (X_p, X_q), both SE2.
class RelativeMotion final : public CopyableFactor<RelativeMotion> {
 public:
  static constexpr char kType[] = "relative_motion";

  RelativeMotion(const lie::BlockKey& key_p, const lie::BlockKey& key_q, const Se2Rmi& rmi);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  // Log(Delta X_pq).
  Eigen::Map<const Eigen::VectorXd> measurement() const override {
    return {measurement_.data(), lie::SE2::kDof};
  }

  const Se2Rmi& rmi() const { return rmi_; }

 private:
  Se2Rmi rmi_;
  Eigen::Matrix3d state_jacobian_;  // rmi_.StateJacobian(), which does not depend on X_p
  lie::SE2::Tangent measurement_;   // Log(rmi_.delta)
};

// Between two extended poses of one IMU robot, bias-corrected with the bias at
// p. Blocks: (T_p SE23, b_p Euclidean(6), T_q SE23).
class ImuRelativeMotion final : public CopyableFactor<ImuRelativeMotion> {
 public:
  static constexpr char kType[] = "imu_relative_motion";

  ImuRelativeMotion(const lie::BlockKey& pose_p, const lie::BlockKey& bias_p,
                    const lie::BlockKey& pose_q, const ImuRmi& rmi);

  bool Evaluate(double const* const* parameters, double* residual,
                double** jacobians) const override;
  // Log(Delta_pq) at the linearization bias.
  Eigen::Map<const Eigen::VectorXd> measurement() const override {
    return {measurement_.data(), lie::SE23::kDof};
  }

  const ImuRmi& rmi() const { return rmi_; }

 private:
  ImuRmi rmi_;
  lie::SE23::Tangent measurement_;  // Log(rmi_.delta)
};

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_RELATIVE_MOTION_H_
