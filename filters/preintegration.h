// Preintegration of a robot's interoceptive inputs into relative motion
// increments (RMIs) between two arbitrary times t_p and t_q, in constant
// memory, and the propagation of a block with a received RMI: the
// preintegrated process model of the paper, Eq. (neigh_odom),
//
//   X_q = f_pq(X_p, Delta X_pq) (+) w_pq,   w_pq ~ N(0, Q_pq),
//
// which robots broadcast (ARCHITECTURE.md, "RMI sharing") so that neighbours
// can propagate their estimate of the sender without its raw inputs. The RMI
// types and their algebra are in factors/relative_motion.h.
//
// Unicycle on SE(2) (filters/unicycle.h), per step with xi = [omega, v, 0]:
//   Delta <- Delta Exp(dt xi),   Q <- A Q A^T + L Q_u L^T,
//   A = Ad(Exp(-dt xi)), L = dt Jr(dt xi),
// so that applying the RMI, X_q = X_p Delta with A_pq = Ad(Delta^-1) and noise
// Q_pq, equals step-by-step dead reckoning with the process model (the
// adjoints compose: prod Ad(Exp(-dt_k xi_k)) = Ad(Delta^-1)).
//
// IMU on SE_2(3) with biases (filters/imu.h), at the fixed bias b_bar set by
// Reset, with u_hat = u - b_bar, U = U(u_hat, dt), J = dU/du_hat and
// Phi = Ad(U^-1) Gamma(dt):
//   Delta <- ImuCompose(Delta, U, dt, 0)         (the Galilean product U_pq U)
//   H     <- Phi H - J                           (bias Jacobian dDelta/db)
//   Q     <- A Q A^T + L Q_d L^T,  A = [[Phi, -J], [0, I]], L = [[J, 0], [0, I]]
// where Q is the covariance of [delta Delta; b_q - b_p] (15x15): the error of
// Delta at the true bias b_p, which includes the bias random walk inside the
// interval. Applying the RMI to (T_p, b_p) uses the first-order bias
// correction Delta(b_p) = Delta Exp(H (b_p - b_bar)) (ImuRmi in
// factors/relative_motion.h):
//   T_q = ImuCompose(T_p, Delta(b_p), dt_pq, g),  b_q = b_p,
//   A_pq = [[Ad(Delta(b_p)^-1) Gamma(dt_pq), Jr(H (b_p - b_bar)) H], [0, I]],
// which for b_p = b_bar equals step-by-step propagation with ImuModel.
//
// The "zero" RMI (the paper: a block brought to time t without an RMI is
// propagated "with a zero RMI"): no motion information, so the increment is
// the identity (for the IMU, Delta = I: the gravity-only, free-fall
// prediction v_q = v_p + g dt, r_q = r_p + v_p dt + g dt^2 / 2; H = 0), and
// the uncertainty of the unknown motion is a random walk in the tangent
// space at X_q with a caller-chosen per-second variance rate:
//   Q_pq = dt_pq diag(variance_rate).
// Pick the rate from the robot's motion envelope (e.g. (max speed)^2 per
// second for positions); the filter then widens the block's covariance
// accordingly.
//
// Q_pq is propagated by the filter's covariance step
// (filters/covariance_propagation.h), so it stays exactly symmetric.
//
// Contract: Integrate throws std::invalid_argument (naming the argument) on
// non-finite inputs (including u - b_bar), a dt that is not finite and > 0,
// or a step whose A or Q is not finite or whose covariance propagation
// overflows (a huge input, or a dt so small that s^2 / dt overflows), and
// then leaves the RMI unchanged; Reset and Zero throw on a non-finite start time, bias, duration
// < 0 or a negative or non-finite variance rate; ApplyRmi throws on
// non-finite states or RMIs.
#ifndef DCLIPSE_FILTERS_PREINTEGRATION_H_
#define DCLIPSE_FILTERS_PREINTEGRATION_H_

#include <Eigen/Core>

#include "factors/relative_motion.h"
#include "filters/covariance_propagation.h"
#include "filters/imu.h"
#include "filters/propagation.h"
#include "filters/unicycle.h"
#include "lie/composite.h"

namespace dclipse::filters {

using factors::ImuRmi;
using factors::Se2Rmi;

class UnicyclePreintegrator {
 public:
  explicit UnicyclePreintegrator(const UnicycleModel& model, double start_time = 0.0);

  // Starts a new interval at start_time: Delta = I, Q = 0.
  void Reset(double start_time);
  // Appends one step of input u held over dt.
  void Integrate(const UnicycleModel::Input& u, double dt);

  // The RMI since the last Reset.
  const Se2Rmi& rmi() const { return rmi_; }
  int num_steps() const { return num_steps_; }
  const UnicycleModel& model() const { return model_; }

  // The zero RMI over [start_time, start_time + duration]; variance_rate is
  // per second, tangent [phi, x, y].
  static Se2Rmi Zero(double start_time, double duration, const Eigen::Vector3d& variance_rate);

 private:
  UnicycleModel model_;
  Se2Rmi rmi_;
  int num_steps_ = 0;
  // One step's A and Q, and the propagation of Q_pq with them (the filter's
  // covariance step); buffers reused from step to step.
  Eigen::MatrixXd step_jacobian_;
  Eigen::MatrixXd step_noise_;
  CovariancePropagator propagator_;
};

class ImuPreintegrator {
 public:
  using Bias = ImuModel::Bias;
  using VarianceRate = Eigen::Matrix<double, 15, 1>;

  // The RMI's gravity is the model's.
  explicit ImuPreintegrator(const ImuModel& model, const Bias& bias = Bias::Zero(),
                            double start_time = 0.0);

  // Starts a new interval at start_time, linearized at `bias` (the sender's
  // current bias estimate): Delta = I, H = 0, Q = 0.
  void Reset(const Bias& bias, double start_time);
  // Appends one step of measured input u = [gyro; accel] held over dt.
  void Integrate(const ImuModel::Input& u, double dt);

  const ImuRmi& rmi() const { return rmi_; }
  int num_steps() const { return num_steps_; }
  const ImuModel& model() const { return model_; }

  // The zero RMI over [start_time, start_time + duration]; variance_rate is
  // per second over [phi; v; r; b_g; b_a].
  static ImuRmi Zero(double start_time, double duration, const VarianceRate& variance_rate,
                     const Eigen::Vector3d& gravity = factors::DefaultGravity());

 private:
  ImuModel model_;
  ImuRmi rmi_;
  int num_steps_ = 0;
  // One step's A and Q, and the propagation of Q_pq with them (the filter's
  // covariance step); buffers reused from step to step.
  Eigen::MatrixXd step_jacobian_;
  Eigen::MatrixXd step_noise_;
  CovariancePropagator propagator_;
};

// The propagation of block (robot, 0) from x_p with the RMI: X_q = X_p Delta,
// A = Ad(Delta^-1), Q = Q_pq.
Propagation ApplyRmi(int robot, const lie::SE2::Element& x_p, const Se2Rmi& rmi);
Propagation ApplyRmi(const lie::CompositeState& state, int robot, const Se2Rmi& rmi);

// The propagation of blocks (robot, 0) and (robot, 1) from (T_p, b_p) with the
// bias-corrected RMI (see the file comment).
Propagation ApplyRmi(int robot, const ImuState& x_p, const ImuRmi& rmi);
Propagation ApplyRmi(const lie::CompositeState& state, int robot, const ImuRmi& rmi);

// Each of them written into *out and reusing its storage (unchanged when
// the RMI or the state is refused).
void ApplyRmi(int robot, const lie::SE2::Element& x_p, const Se2Rmi& rmi, Propagation* out);
void ApplyRmi(const lie::CompositeState& state, int robot, const Se2Rmi& rmi, Propagation* out);
void ApplyRmi(int robot, const ImuState& x_p, const ImuRmi& rmi, Propagation* out);
void ApplyRmi(const lie::CompositeState& state, int robot, const ImuRmi& rmi, Propagation* out);

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_PREINTEGRATION_H_
