#include "filters/imu.h"

#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include <Eigen/Geometry>

#include "filters/input_checks.h"
#include "lie/coefficients.h"
#include "lie/matrix_checks.h"
#include "lie/so3.h"

namespace dclipse::filters {
namespace internal {
namespace {

// Below this angle CoefficientG uses its series: the closed form
// (4E - C)/theta^2 cancels to ~300 eps/theta^2 relative (7e-14 at theta = 1,
// 2e-14 at 2), and the twelve terms below reach 1e-20 relative at theta = 2.
constexpr double kTaylorThresholdG = 2.0;

double TaylorG(double t) {
  // sum_{m>=1} (-1)^(m+1) 2m t^(m-1) / (2m+4)!
  constexpr double c[] = {2.0 / 720.0,
                          -4.0 / 40320.0,
                          6.0 / 3628800.0,
                          -8.0 / 479001600.0,
                          10.0 / 87178291200.0,
                          -12.0 / 20922789888000.0,
                          14.0 / 6402373705728000.0,
                          -16.0 / 2432902008176640000.0,
                          18.0 / 1124000727777607680000.0,
                          -20.0 / 620448401733239439360000.0,
                          22.0 / 403291461126605635584000000.0,
                          -24.0 / 304888344611713860501504000000.0};
  return lie::internal::Horner(c, t);
}

// d(c1 Phi a + c2 Phi^2 a)/dphi for coefficients c1(theta), c2(theta) with
// c1p = c1'/theta and c2p = c2'/theta; uses Phi a = phi x a and
// Phi^2 a = phi (phi.a) - theta^2 a.
Eigen::Matrix3d SeriesDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a, double c1,
                                 double c1p, double c2, double c2p) {
  const double phi_dot_a = phi.dot(a);
  const Eigen::Vector3d phi_cross_a = phi.cross(a);
  const Eigen::Vector3d phi2_a = phi * phi_dot_a - phi.squaredNorm() * a;
  Eigen::Matrix3d d = -c1 * lie::Skew(a) + c1p * phi_cross_a * phi.transpose() +
                      c2 * (phi * a.transpose() - 2.0 * a * phi.transpose()) +
                      c2p * phi2_a * phi.transpose();
  d.diagonal().array() += c2 * phi_dot_a;
  return d;
}

}  // namespace

double CoefficientG(double theta_squared) {
  return CoefficientG(lie::internal::RotationCoefficients(theta_squared));
}

double CoefficientG(const lie::internal::RotationCoefficients& k) {
  const double t = k.theta_squared();
  if (t < kTaylorThresholdG * kTaylorThresholdG) return TaylorG(t);
  return (4.0 * k.E() - k.C()) / t;
}

Eigen::Matrix3d SecondOrderJacobian(const Eigen::Vector3d& phi) {
  return SecondOrderJacobian(phi, lie::internal::RotationCoefficients(phi.squaredNorm()));
}

Eigen::Matrix3d SecondOrderJacobian(const Eigen::Vector3d& phi,
                                    const lie::internal::RotationCoefficients& k) {
  // phi^ phi^ = phi phi^T - theta^2 I, as in SO3::JlWith.
  return lie::internal::RotationPolynomial(lie::internal::MulAdd(-k.E(), k.theta_squared(), 0.5),
                                           k.C(), k.E(), phi);
}

Eigen::Matrix3d JlTimesVectorDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a) {
  return JlTimesVectorDerivative(phi, a, lie::internal::RotationCoefficients(phi.squaredNorm()));
}

Eigen::Matrix3d JlTimesVectorDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a,
                                        const lie::internal::RotationCoefficients& k) {
  return SeriesDerivative(phi, a, k.B(), 2.0 * k.E() - k.C(), k.C(), -2.0 * k.F());
}

Eigen::Matrix3d SecondOrderJacobianTimesVectorDerivative(const Eigen::Vector3d& phi,
                                                         const Eigen::Vector3d& a) {
  return SecondOrderJacobianTimesVectorDerivative(
      phi, a, lie::internal::RotationCoefficients(phi.squaredNorm()));
}

Eigen::Matrix3d SecondOrderJacobianTimesVectorDerivative(
    const Eigen::Vector3d& phi, const Eigen::Vector3d& a,
    const lie::internal::RotationCoefficients& k) {
  return SeriesDerivative(phi, a, k.C(), -2.0 * k.F(), k.E(), -CoefficientG(k));
}

}  // namespace internal

namespace {

void CheckStep(const ImuModel::Input& u, double dt, const char* where) {
  lie::RequireFinite(u, where, "input u = [gyro; accel]");
  internal::CheckTimeStep(dt, where);
}

void CheckState(const ImuState& x, const char* where) {
  lie::RequireFinite(x.pose, where, "state pose");
  lie::RequireFinite(x.bias, where, "state bias");
}

// u - b after checking u, dt, the state and the difference (which overflows
// for finite but huge u and b), all on behalf of `where`.
ImuModel::Input CheckedUnbiasedInput(const ImuState& x, const ImuModel::Input& u, double dt,
                                     const char* where) {
  CheckStep(u, dt, where);
  CheckState(x, where);
  const ImuModel::Input unbiased = u - x.bias;
  lie::RequireFinite(unbiased, where, "u - bias");
  return unbiased;
}

// One step's rotation phi = dt omega_hat and specific force a_hat, with the
// rotation coefficients and O = Exp(phi) evaluated once for both U and J.
struct Step {
  Step(const ImuModel::Input& unbiased, double time_step)
      : dt(time_step),
        phi(time_step * unbiased.head<3>()),
        a(unbiased.tail<3>()),
        k(phi.squaredNorm()),
        exp(lie::SO3::ExpWith(phi, k)) {}

  double dt;
  Eigen::Vector3d phi;
  Eigen::Vector3d a;
  lie::internal::RotationCoefficients k;
  Eigen::Matrix3d exp;
};

// U = (O, dt Jl(phi) a, dt^2 W(phi) a), with Jl(phi) a = a + B Phi a + C Phi^2 a
// and W(phi) a = a/2 + C Phi a + E Phi^2 a (Phi a = phi x a).
lie::SE23::Element IncrementOf(const Step& s) {
  const Eigen::Vector3d phi_a = s.phi.cross(s.a);
  const Eigen::Vector3d phi2_a = s.phi.cross(phi_a);
  lie::SE23::Element u = lie::SE23::Identity();
  u.topLeftCorner<3, 3>() = s.exp;
  u.block<3, 1>(0, 3) = s.dt * (s.a + s.k.B() * phi_a + s.k.C() * phi2_a);
  u.block<3, 1>(0, 4) = (s.dt * s.dt) * (0.5 * s.a + s.k.C() * phi_a + s.k.E() * phi2_a);
  return u;
}

// J = dU/du_hat, the block matrix of the file comment of imu.h.
ImuModel::InputJacobian IncrementJacobianOf(const Step& s) {
  const Eigen::Matrix3d ot = s.exp.transpose();
  const Eigen::Matrix3d jr = lie::SO3::JlWith(-s.phi, s.k);  // Jr(phi) = Jl(-phi)
  const double dt2 = s.dt * s.dt;
  ImuModel::InputJacobian j;
  j.block<3, 3>(0, 0) = s.dt * jr;
  j.block<3, 3>(0, 3).setZero();
  j.block<3, 3>(3, 0) = dt2 * (ot * internal::JlTimesVectorDerivative(s.phi, s.a, s.k));
  j.block<3, 3>(3, 3) = s.dt * jr;
  j.block<3, 3>(6, 0) =
      (dt2 * s.dt) * (ot * internal::SecondOrderJacobianTimesVectorDerivative(s.phi, s.a, s.k));
  j.block<3, 3>(6, 3) = dt2 * (ot * internal::SecondOrderJacobian(s.phi, s.k));
  return j;
}

// A = [[Ad(U^-1) Gamma(dt), -J], [0, I]].
void WriteStateJacobian(const lie::SE23::Element& increment, const ImuModel::InputJacobian& j,
                        double dt, ImuModel::Matrix15Map a) {
  a.topLeftCorner<9, 9>() = factors::ImuComposeJacobian(increment, dt);
  a.topRightCorner<9, 6>() = -j;
  a.bottomLeftCorner<6, 9>().setZero();
  a.bottomRightCorner<6, 6>().setIdentity();
}

}  // namespace

ImuModel::ImuModel(const ImuNoise& noise, const Eigen::Vector3d& gravity)
    : noise_(noise), gravity_(gravity) {
  internal::CheckNonNegative(noise.gyro_density, "ImuModel", "gyro_density");
  internal::CheckNonNegative(noise.accel_density, "ImuModel", "accel_density");
  internal::CheckNonNegative(noise.gyro_bias_walk, "ImuModel", "gyro_bias_walk");
  internal::CheckNonNegative(noise.accel_bias_walk, "ImuModel", "accel_bias_walk");
  lie::RequireFinite(gravity, "ImuModel", "gravity");
}

lie::SE23::Element ImuModel::Increment(const Input& unbiased, double dt) {
  CheckStep(unbiased, dt, "ImuModel::Increment");
  return IncrementOf(Step(unbiased, dt));
}

ImuModel::InputJacobian ImuModel::IncrementJacobian(const Input& unbiased, double dt) {
  CheckStep(unbiased, dt, "ImuModel::IncrementJacobian");
  return IncrementJacobianOf(Step(unbiased, dt));
}

ImuState ImuModel::Predict(const ImuState& x, const Input& u, double dt, const Noise& w) const {
  CheckStep(u, dt, "ImuModel::Predict");
  CheckState(x, "ImuModel::Predict");
  lie::RequireFinite(w, "ImuModel::Predict", "noise w");
  ImuState next;
  next.pose = factors::ImuCompose(x.pose, Increment(u - x.bias + w.head<6>(), dt), dt, gravity_);
  next.bias = x.bias + w.tail<6>();
  return next;
}

std::pair<ImuModel::Matrix15, ImuModel::Matrix15> ImuModel::LinearizeAt(const ImuState& x,
                                                                        const Input& u, double dt,
                                                                        const char* where) const {
  const Input unbiased = CheckedUnbiasedInput(x, u, dt, where);
  lie::SE23::Element increment;
  std::pair<Matrix15, Matrix15> a_and_q;
  LinearizeUnchecked(unbiased, dt, &increment, Matrix15Map(a_and_q.first.data()),
                     Matrix15Map(a_and_q.second.data()));
  return a_and_q;
}

ImuModel::Matrix15 ImuModel::StateJacobian(const ImuState& x, const Input& u, double dt) const {
  return LinearizeAt(x, u, dt, "ImuModel::StateJacobian").first;
}

ImuModel::NoiseJacobianMatrix ImuModel::NoiseJacobian(const ImuState& x, const Input& u,
                                                      double dt) const {
  CheckStep(u, dt, "ImuModel::NoiseJacobian");
  CheckState(x, "ImuModel::NoiseJacobian");
  NoiseJacobianMatrix l = NoiseJacobianMatrix::Zero();
  l.topLeftCorner<9, 6>() = IncrementJacobianOf(Step(u - x.bias, dt));
  l.bottomRightCorner<6, 6>().setIdentity();
  return l;
}

ImuModel::DiscreteNoiseMatrix ImuModel::DiscreteNoise(double dt) const {
  internal::CheckTimeStep(dt, "ImuModel::DiscreteNoise");
  return DiscreteVariances(dt).asDiagonal();
}

ImuModel::Matrix15 ImuModel::ProcessNoise(const ImuState& x, const Input& u, double dt) const {
  return LinearizeAt(x, u, dt, "ImuModel::ProcessNoise").second;
}

ImuModel::Noise ImuModel::DiscreteVariances(double dt) const {
  Noise variances;
  variances.segment<3>(0).setConstant(noise_.gyro_density * noise_.gyro_density / dt);
  variances.segment<3>(3).setConstant(noise_.accel_density * noise_.accel_density / dt);
  variances.segment<3>(6).setConstant(noise_.gyro_bias_walk * noise_.gyro_bias_walk * dt);
  variances.segment<3>(9).setConstant(noise_.accel_bias_walk * noise_.accel_bias_walk * dt);
  return variances;
}

void ImuModel::WriteNoise(const InputJacobian& j, double dt, Matrix15Map q) const {
  // L Q_d L^T with L = [[J, 0], [0, I]] and Q_d = diag(q_k). Its navigation
  // block J diag(q_1..6) J^T is one vectorized product; its lower triangle
  // is mirrored onto the upper, so that Q is exactly symmetric.
  const Noise variances = DiscreteVariances(dt);
  const InputJacobian jq = j * variances.head<6>().asDiagonal();
  q.topLeftCorner<9, 9>().noalias() = jq.lazyProduct(j.transpose());
  q.topLeftCorner<9, 9>().triangularView<Eigen::StrictlyUpper>() =
      q.topLeftCorner<9, 9>().transpose();
  q.topRightCorner<9, 6>().setZero();
  q.bottomLeftCorner<6, 9>().setZero();
  q.bottomRightCorner<6, 6>() = variances.tail<6>().asDiagonal();
}

void ImuModel::Linearize(const Input& unbiased, double dt, lie::SE23::Element* increment,
                         Matrix15Map a, Matrix15Map q, const char* where) const {
  lie::RequireFinite(unbiased, where, "u - bias");
  internal::CheckTimeStep(dt, where);
  LinearizeUnchecked(unbiased, dt, increment, a, q);
}

void ImuModel::LinearizeUnchecked(const Input& unbiased, double dt, lie::SE23::Element* increment,
                                  Matrix15Map a, Matrix15Map q) const {
  const Step step(unbiased, dt);
  *increment = IncrementOf(step);
  const InputJacobian j = IncrementJacobianOf(step);
  WriteStateJacobian(*increment, j, dt, a);
  WriteNoise(j, dt, q);
}

Propagation ImuModel::Propagate(int robot, const ImuState& x, const Input& u, double dt) const {
  Propagation propagation;
  Propagate(robot, x, u, dt, &propagation);
  return propagation;
}

Propagation ImuModel::Propagate(const lie::CompositeState& state, int robot, const Input& u,
                                double dt) const {
  return Propagate(robot, GetImuState(state, robot), u, dt);
}

void ImuModel::Propagate(int robot, const ImuState& x, const Input& u, double dt,
                         Propagation* out) const {
  // Checked before *out changes, so that a refused step leaves it as it was.
  const Input unbiased = CheckedUnbiasedInput(x, u, dt, "ImuModel::Propagate");
  out->jacobian.resize(15, 15);
  out->noise.resize(15, 15);
  lie::SE23::Element increment;
  LinearizeUnchecked(unbiased, dt, &increment, Matrix15Map(out->jacobian.data()),
                     Matrix15Map(out->noise.data()));
  out->keys.assign({lie::BlockKey{robot, 0}, lie::BlockKey{robot, 1}});
  out->values.resize(2);
  SetValueInPlace<lie::SE23>(factors::ImuCompose(x.pose, increment, dt, gravity_), &out->values[0]);
  SetValueInPlace<lie::EuclideanX>(x.bias, &out->values[1]);
}

void ImuModel::Propagate(const lie::CompositeState& state, int robot, const Input& u, double dt,
                         Propagation* out) const {
  Propagate(robot, GetImuState(state, robot), u, dt, out);
}

ImuState GetImuState(const lie::CompositeState& state, int robot) {
  ImuState x;
  x.pose = state.Get<lie::SE23>(lie::BlockKey{robot, 0});
  const Eigen::VectorXd& bias = state.Get<lie::EuclideanX>(lie::BlockKey{robot, 1});
  if (bias.size() != 6) {
    throw std::invalid_argument("GetImuState: bias block " + lie::ToString({robot, 1}) +
                                " must have 6 entries [gyro; accel], got " +
                                std::to_string(bias.size()));
  }
  x.bias = bias;
  return x;
}

}  // namespace dclipse::filters
