#include "filters/imu.h"

#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "filters/input_checks.h"
#include "lie/coefficients.h"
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
  if (theta_squared < kTaylorThresholdG * kTaylorThresholdG) return TaylorG(theta_squared);
  const lie::internal::RotationCoefficients k(theta_squared);
  return (4.0 * k.E() - k.C()) / theta_squared;
}

Eigen::Matrix3d SecondOrderJacobian(const Eigen::Vector3d& phi) {
  const lie::internal::RotationCoefficients k(phi.squaredNorm());
  const Eigen::Matrix3d s = lie::Skew(phi);
  Eigen::Matrix3d w = k.C() * s + k.E() * (s * s);
  w.diagonal().array() += 0.5;
  return w;
}

Eigen::Matrix3d JlTimesVectorDerivative(const Eigen::Vector3d& phi, const Eigen::Vector3d& a) {
  const lie::internal::RotationCoefficients k(phi.squaredNorm());
  return SeriesDerivative(phi, a, k.B(), 2.0 * k.E() - k.C(), k.C(), -2.0 * k.F());
}

Eigen::Matrix3d SecondOrderJacobianTimesVectorDerivative(const Eigen::Vector3d& phi,
                                                         const Eigen::Vector3d& a) {
  const double t = phi.squaredNorm();
  const lie::internal::RotationCoefficients k(t);
  return SeriesDerivative(phi, a, k.C(), -2.0 * k.F(), k.E(), -CoefficientG(t));
}

}  // namespace internal

namespace {

void CheckStep(const ImuModel::Input& u, double dt, const char* where) {
  internal::CheckFinite(u, where, "input u = [gyro; accel]");
  internal::CheckTimeStep(dt, where);
}

void CheckState(const ImuState& x, const char* where) {
  internal::CheckFinite(x.pose, where, "state pose");
  internal::CheckFinite(x.bias, where, "state bias");
}

}  // namespace

ImuModel::ImuModel(const ImuNoise& noise, const Eigen::Vector3d& gravity)
    : noise_(noise), gravity_(gravity) {
  internal::CheckNonNegative(noise.gyro_density, "ImuModel", "gyro_density");
  internal::CheckNonNegative(noise.accel_density, "ImuModel", "accel_density");
  internal::CheckNonNegative(noise.gyro_bias_walk, "ImuModel", "gyro_bias_walk");
  internal::CheckNonNegative(noise.accel_bias_walk, "ImuModel", "accel_bias_walk");
  internal::CheckFinite(gravity, "ImuModel", "gravity");
}

lie::SE23::Element ImuModel::Increment(const Input& unbiased, double dt) {
  CheckStep(unbiased, dt, "ImuModel::Increment");
  const Eigen::Vector3d phi = dt * unbiased.head<3>();
  const Eigen::Vector3d a = unbiased.tail<3>();
  const lie::internal::RotationCoefficients k(phi.squaredNorm());
  const Eigen::Matrix3d s = lie::Skew(phi);
  const Eigen::Matrix3d s2 = s * s;
  Eigen::Matrix3d jl = k.B() * s + k.C() * s2;
  jl.diagonal().array() += 1.0;
  Eigen::Matrix3d w = k.C() * s + k.E() * s2;
  w.diagonal().array() += 0.5;
  lie::SE23::Element u = lie::SE23::Identity();
  u.topLeftCorner<3, 3>() = lie::SO3::ExpWith(phi, k);
  u.block<3, 1>(0, 3) = dt * (jl * a);
  u.block<3, 1>(0, 4) = (dt * dt) * (w * a);
  return u;
}

ImuModel::InputJacobian ImuModel::IncrementJacobian(const Input& unbiased, double dt) {
  CheckStep(unbiased, dt, "ImuModel::IncrementJacobian");
  const Eigen::Vector3d phi = dt * unbiased.head<3>();
  const Eigen::Vector3d a = unbiased.tail<3>();
  const lie::internal::RotationCoefficients k(phi.squaredNorm());
  const Eigen::Matrix3d ot = lie::SO3::ExpWith(phi, k).transpose();
  const Eigen::Matrix3d jr = ot * lie::SO3::JlWith(phi, k);  // Exp(-phi) Jl(phi) = Jr(phi)
  const double dt2 = dt * dt;
  InputJacobian j;
  j.block<3, 3>(0, 0) = dt * jr;
  j.block<3, 3>(0, 3).setZero();
  j.block<3, 3>(3, 0) = dt2 * (ot * internal::JlTimesVectorDerivative(phi, a));
  j.block<3, 3>(3, 3) = dt * jr;
  j.block<3, 3>(6, 0) =
      (dt2 * dt) * (ot * internal::SecondOrderJacobianTimesVectorDerivative(phi, a));
  j.block<3, 3>(6, 3) = dt2 * (ot * internal::SecondOrderJacobian(phi));
  return j;
}

ImuState ImuModel::Predict(const ImuState& x, const Input& u, double dt, const Noise& w) const {
  CheckStep(u, dt, "ImuModel::Predict");
  CheckState(x, "ImuModel::Predict");
  internal::CheckFinite(w, "ImuModel::Predict", "noise w");
  ImuState next;
  next.pose = factors::ImuCompose(x.pose, Increment(u - x.bias + w.head<6>(), dt), dt, gravity_);
  next.bias = x.bias + w.tail<6>();
  return next;
}

ImuModel::Matrix15 ImuModel::StateJacobian(const ImuState& x, const Input& u, double dt) const {
  CheckStep(u, dt, "ImuModel::StateJacobian");
  CheckState(x, "ImuModel::StateJacobian");
  const Input unbiased = u - x.bias;
  Matrix15 a = Matrix15::Identity();
  a.topLeftCorner<9, 9>() = factors::ImuComposeJacobian(Increment(unbiased, dt), dt);
  a.topRightCorner<9, 6>() = -IncrementJacobian(unbiased, dt);
  return a;
}

ImuModel::NoiseJacobianMatrix ImuModel::NoiseJacobian(const ImuState& x, const Input& u,
                                                      double dt) const {
  CheckStep(u, dt, "ImuModel::NoiseJacobian");
  CheckState(x, "ImuModel::NoiseJacobian");
  NoiseJacobianMatrix l = NoiseJacobianMatrix::Zero();
  l.topLeftCorner<9, 6>() = IncrementJacobian(u - x.bias, dt);
  l.bottomRightCorner<6, 6>().setIdentity();
  return l;
}

ImuModel::DiscreteNoiseMatrix ImuModel::DiscreteNoise(double dt) const {
  internal::CheckTimeStep(dt, "ImuModel::DiscreteNoise");
  Noise variances;
  variances.segment<3>(0).setConstant(noise_.gyro_density * noise_.gyro_density / dt);
  variances.segment<3>(3).setConstant(noise_.accel_density * noise_.accel_density / dt);
  variances.segment<3>(6).setConstant(noise_.gyro_bias_walk * noise_.gyro_bias_walk * dt);
  variances.segment<3>(9).setConstant(noise_.accel_bias_walk * noise_.accel_bias_walk * dt);
  return variances.asDiagonal();
}

ImuModel::Matrix15 ImuModel::ProcessNoise(const ImuState& x, const Input& u, double dt) const {
  CheckStep(u, dt, "ImuModel::ProcessNoise");
  CheckState(x, "ImuModel::ProcessNoise");
  return NoiseFrom(IncrementJacobian(u - x.bias, dt), dt);
}

ImuModel::Matrix15 ImuModel::NoiseFrom(const InputJacobian& j, double dt) const {
  // L Q_d L^T with L = [[J, 0], [0, I]] and Q_d diagonal.
  const DiscreteNoiseMatrix qd = DiscreteNoise(dt);
  const Eigen::Matrix<double, 9, 9> nav = j * qd.diagonal().head<6>().asDiagonal() * j.transpose();
  Matrix15 q = Matrix15::Zero();
  q.topLeftCorner<9, 9>() = 0.5 * (nav + nav.transpose());
  q.bottomRightCorner<6, 6>() = qd.bottomRightCorner<6, 6>();
  return q;
}

Propagation ImuModel::Propagate(int robot, const ImuState& x, const Input& u, double dt) const {
  CheckStep(u, dt, "ImuModel::Propagate");
  CheckState(x, "ImuModel::Propagate");
  const Input unbiased = u - x.bias;
  const lie::SE23::Element increment = Increment(unbiased, dt);
  const InputJacobian j = IncrementJacobian(unbiased, dt);
  Propagation propagation;
  propagation.keys = {lie::BlockKey{robot, 0}, lie::BlockKey{robot, 1}};
  propagation.values = {lie::BlockValue(lie::GroupValue<lie::SE23>{
                            factors::ImuCompose(x.pose, increment, dt, gravity_)}),
                        lie::BlockValue(lie::GroupValue<lie::EuclideanX>{Eigen::VectorXd(x.bias)})};
  Matrix15 a = Matrix15::Identity();
  a.topLeftCorner<9, 9>() = factors::ImuComposeJacobian(increment, dt);
  a.topRightCorner<9, 6>() = -j;
  propagation.jacobian = a;
  propagation.noise = NoiseFrom(j, dt);
  return propagation;
}

Propagation ImuModel::Propagate(const lie::CompositeState& state, int robot, const Input& u,
                                double dt) const {
  return Propagate(robot, GetImuState(state, robot), u, dt);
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
