// The 3D IMU process model on SE_2(3) with gyro and accelerometer biases
// (navlie's IMUKinematics; the MILUV robots of the paper, state
// (T in SE_2(3), b = [b_g; b_a] in R^6), model f_i of Eq. (local_odom)).
//
// Kinematics: C' = C omega^, v' = C a + g, r' = v, with the body rate omega
// and specific force a held constant over dt. Their exact discretization is
//
//   T_k = G(dt) T_{k-1} D(dt) U(u_hat, dt),   b_k = b_{k-1} + w_b,
//   u_hat = [omega_hat; a_hat] = u - b_{k-1} + w,
//   U = (Exp(phi), dt Jl(phi) a_hat, dt^2 W(phi) a_hat) in SE_2(3),  phi = dt omega_hat,
//
// with u = [gyro; accel] the measurement, G and D as in
// factors/relative_motion.h (T_k = ImuCompose(T_{k-1}, U, dt, g)), and
// W(phi) = sum_n (phi^)^n / (n+2)! = I/2 + C phi^ + E phi^ phi^ (the N/2 of
// Barfoot, eq. 9.211; coefficients of lie/coefficients.h).
//
// Noise: w = [w_g; w_a] is the input error (true minus measured),
// w ~ N(0, diag(s_g^2 / dt, s_a^2 / dt)) from the continuous noise densities
// s_g (rad/s/sqrt(Hz)) and s_a (m/s^2/sqrt(Hz)); the bias random walk
// w_b = [w_bg; w_ba] ~ N(0, diag(s_bg^2 dt, s_ba^2 dt)) from the random-walk
// densities s_bg (rad/s^2/sqrt(Hz)) and s_ba (m/s^3/sqrt(Hz)).
//
// Error state [delta T (9, right perturbation, [phi; v; r]); delta b (6)]:
//
//   A = [[Ad(U^-1) Gamma(dt), -J], [0, I]],   L = [[J, 0], [0, I]],
//   Q = L diag(s_g^2/dt, s_a^2/dt, s_bg^2 dt, s_ba^2 dt) L^T,
//
// with Gamma as in factors/relative_motion.h and J = dU/du_hat the input
// Jacobian (U(u_hat + du) = U(u_hat) Exp(J du) to first order), in closed form
// (IncrementJacobian). With Phi = phi^, O = Exp(phi):
//
//   J = [[dt Jr(phi),            0              ],
//        [dt^2 O^T M(phi, a_hat), dt Jr(phi)     ],
//        [dt^3 O^T K(phi, a_hat), dt^2 O^T W(phi)]],
//   M(phi, a) = d(Jl(phi) a)/dphi,   K(phi, a) = d(W(phi) a)/dphi,
//
// both of the form d(c1(theta) Phi a + c2(theta) Phi^2 a)/dphi =
//   -c1 a^ + (c1'/theta) (Phi a) phi^T
//   + c2 ((phi.a) I + phi a^T - 2 a phi^T) + (c2'/theta) (Phi^2 a) phi^T,
// with (c1, c2) = (B, C) for Jl and (C, E) for W, and B'/theta = 2E - C,
// C'/theta = -2F, E'/theta = -G, G = (4E - C)/theta^2 (internal::CoefficientG).
//
// Contract: noise densities must be finite and >= 0, gravity finite; every
// function throws std::invalid_argument, naming the argument, if the input,
// state or noise is not finite, or dt is not finite and > 0. Propagate on a
// CompositeState needs the SE23 block (robot, 0) and the 6-vector (robot, 1).
#ifndef DCLIPSE_FILTERS_IMU_H_
#define DCLIPSE_FILTERS_IMU_H_

#include <utility>

#include <Eigen/Core>

#include "factors/relative_motion.h"
#include "filters/propagation.h"
#include "lie/coefficients.h"
#include "lie/composite.h"
#include "lie/sek3.h"

namespace dclipse::filters {

// Continuous-time noise densities of an IMU.
struct ImuNoise {
  double gyro_density = 0.0;     // rad/s/sqrt(Hz)
  double accel_density = 0.0;    // m/s^2/sqrt(Hz)
  double gyro_bias_walk = 0.0;   // rad/s^2/sqrt(Hz)
  double accel_bias_walk = 0.0;  // m/s^3/sqrt(Hz)
};

// An IMU robot's local state: the extended pose (block (robot, 0)) and the
// biases [gyro; accel] (block (robot, 1)).
struct ImuState {
  lie::SE23::Element pose = lie::SE23::Identity();
  Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();
};

class ImuModel {
 public:
  using Input = Eigen::Matrix<double, 6, 1>;   // [gyro (rad/s); accel (m/s^2)]
  using Bias = Eigen::Matrix<double, 6, 1>;    // [b_g; b_a]
  using Noise = Eigen::Matrix<double, 12, 1>;  // [w_g; w_a; w_bg; w_ba]
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  using Matrix15Map = Eigen::Map<Matrix15>;
  using NoiseJacobianMatrix = Eigen::Matrix<double, 15, 12>;
  using DiscreteNoiseMatrix = Eigen::Matrix<double, 12, 12>;
  using InputJacobian = Eigen::Matrix<double, 9, 6>;

  // Throws std::invalid_argument if a density is negative or not finite, or
  // gravity is not finite.
  explicit ImuModel(const ImuNoise& noise,
                    const Eigen::Vector3d& gravity = factors::DefaultGravity());

  const ImuNoise& noise() const { return noise_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }

  // U(u_hat, dt) for a bias-free input u_hat, as an SE_2(3) element.
  static lie::SE23::Element Increment(const Input& unbiased, double dt);
  // J = dU/du_hat (right perturbation of U), 9x6.
  static InputJacobian IncrementJacobian(const Input& unbiased, double dt);

  // (ImuCompose(T, U(u - b + w_u), dt, g), b + w_b) with w = [w_u; w_b].
  ImuState Predict(const ImuState& x, const Input& u, double dt,
                   const Noise& w = Noise::Zero()) const;

  // A, 15x15 over [delta T; delta b].
  Matrix15 StateJacobian(const ImuState& x, const Input& u, double dt) const;
  // L, 15x12, columns [w_g; w_a; w_bg; w_ba].
  NoiseJacobianMatrix NoiseJacobian(const ImuState& x, const Input& u, double dt) const;
  // diag(s_g^2/dt I3, s_a^2/dt I3, s_bg^2 dt I3, s_ba^2 dt I3).
  DiscreteNoiseMatrix DiscreteNoise(double dt) const;
  // Q = L DiscreteNoise(dt) L^T.
  Matrix15 ProcessNoise(const ImuState& x, const Input& u, double dt) const;

  // One step at the bias-free input u_hat = u - b: the increment U(u_hat, dt),
  // A and Q (15x15, as StateJacobian and ProcessNoise), from one evaluation
  // of the rotation coefficients, written into any column-major 15x15
  // storage (a Propagation's, a preintegrator's buffers). What Propagate and
  // ImuPreintegrator both use. Throws std::invalid_argument naming `where`,
  // writing nothing, if u_hat is not finite or dt is not finite and > 0.
  void Linearize(const Input& unbiased, double dt, lie::SE23::Element* increment, Matrix15Map a,
                 Matrix15Map q, const char* where = "ImuModel::Linearize") const;

  // The propagation of blocks (robot, 0) (SE23) and (robot, 1) (6-vector).
  Propagation Propagate(int robot, const ImuState& x, const Input& u, double dt) const;
  Propagation Propagate(const lie::CompositeState& state, int robot, const Input& u,
                        double dt) const;
  // The same, written into *out and reusing its storage: a filter loop that
  // keeps one Propagation does not allocate after its first step.
  void Propagate(int robot, const ImuState& x, const Input& u, double dt, Propagation* out) const;
  void Propagate(const lie::CompositeState& state, int robot, const Input& u, double dt,
                 Propagation* out) const;

 private:
  // Linearize without its checks, for callers that made them.
  void LinearizeUnchecked(const Input& unbiased, double dt, lie::SE23::Element* increment,
                          Matrix15Map a, Matrix15Map q) const;
  // (A, Q) at state x, checking the input and state on behalf of `where`.
  std::pair<Matrix15, Matrix15> LinearizeAt(const ImuState& x, const Input& u, double dt,
                                            const char* where) const;
  // The diagonal of DiscreteNoise(dt).
  Noise DiscreteVariances(double dt) const;
  // Q = L DiscreteNoise(dt) L^T for the input Jacobian J, into a 15x15 q.
  void WriteNoise(const InputJacobian& j, double dt, Matrix15Map q) const;

  ImuNoise noise_;
  Eigen::Vector3d gravity_;
};

// Reads an IMU robot's two blocks from a state; throws std::invalid_argument
// if a block is absent, of another group, or the bias is not a 6-vector.
ImuState GetImuState(const lie::CompositeState& state, int robot);

namespace internal {

// G = (4E - C)/theta^2 = -E'(theta)/theta, with a Taylor branch below
// theta = 2, where the closed form's cancellation would cost more than
// ~1e-14 relative.
// Each helper also takes the coefficients at |phi|^2 when the caller has
// them (one IMU step evaluates them once).
double CoefficientG(double theta_squared);
double CoefficientG(const lie::internal::RotationCoefficients& k);
// W(phi) = I/2 + C phi^ + E phi^ phi^.
Eigen::Matrix3d SecondOrderJacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d SecondOrderJacobian(const Eigen::Vector3d& phi,
                                    const lie::internal::RotationCoefficients& k);
// d(Jl(phi) a)/dphi and d(W(phi) a)/dphi.
Eigen::Matrix3d JlTimesVectorDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a);
Eigen::Matrix3d JlTimesVectorDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a,
                                        const lie::internal::RotationCoefficients& k);
Eigen::Matrix3d SecondOrderJacobianTimesVectorDerivative(const Eigen::Vector3d& phi,
                                                         const Eigen::Vector3d& a);
Eigen::Matrix3d SecondOrderJacobianTimesVectorDerivative(
    const Eigen::Vector3d& phi, const Eigen::Vector3d& a,
    const lie::internal::RotationCoefficients& k);

}  // namespace internal
}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_IMU_H_
