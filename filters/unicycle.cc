#include "filters/unicycle.h"

#include "filters/input_checks.h"
#include "lie/matrix_checks.h"

namespace dclipse::filters {
namespace {

void CheckStep(const UnicycleModel::Input& u, double dt, const char* where) {
  lie::RequireFinite(u, where, "input u = [omega, v]");
  internal::CheckTimeStep(dt, where);
}

}  // namespace

UnicycleModel::UnicycleModel(const UnicycleNoise& noise) : noise_(noise) {
  internal::CheckNonNegative(noise.gyro_std, "UnicycleModel", "gyro_std");
  internal::CheckNonNegative(noise.speed_std, "UnicycleModel", "speed_std");
  internal::CheckNonNegative(noise.lateral_std, "UnicycleModel", "lateral_std");
}

lie::SE2::Element UnicycleModel::Predict(const lie::SE2::Element& x, const Input& u, double dt,
                                         const Eigen::Vector3d& w) const {
  CheckStep(u, dt, "UnicycleModel::Predict");
  lie::RequireFinite(x, "UnicycleModel::Predict", "state");
  lie::RequireFinite(w, "UnicycleModel::Predict", "input error w");
  return x * lie::SE2::Exp(dt * (TwistOf(u) + w));
}

Eigen::Matrix3d UnicycleModel::StateJacobian(const Input& u, double dt) const {
  CheckStep(u, dt, "UnicycleModel::StateJacobian");
  return lie::SE2::Adjoint(lie::SE2::Exp(-dt * TwistOf(u)));
}

Eigen::Matrix3d UnicycleModel::NoiseJacobian(const Input& u, double dt) const {
  CheckStep(u, dt, "UnicycleModel::NoiseJacobian");
  return dt * lie::SE2::Jr(dt * TwistOf(u));
}

Eigen::Matrix3d UnicycleModel::InputCovariance() const {
  return Eigen::Vector3d(noise_.gyro_std * noise_.gyro_std, noise_.speed_std * noise_.speed_std,
                         noise_.lateral_std * noise_.lateral_std)
      .asDiagonal();
}

Eigen::Matrix3d UnicycleModel::ProcessNoise(const Input& u, double dt) const {
  const Eigen::Matrix3d l = NoiseJacobian(u, dt);
  const Eigen::Matrix3d q = l * InputCovariance() * l.transpose();
  return 0.5 * (q + q.transpose());
}

Propagation UnicycleModel::Propagate(int robot, const lie::SE2::Element& x, const Input& u,
                                     double dt) const {
  Propagation propagation;
  Propagate(robot, x, u, dt, &propagation);
  return propagation;
}

Propagation UnicycleModel::Propagate(const lie::CompositeState& state, int robot, const Input& u,
                                     double dt) const {
  return Propagate(robot, state.Get<lie::SE2>(lie::BlockKey{robot, 0}), u, dt);
}

void UnicycleModel::Propagate(int robot, const lie::SE2::Element& x, const Input& u, double dt,
                              Propagation* out) const {
  CheckStep(u, dt, "UnicycleModel::Propagate");
  lie::RequireFinite(x, "UnicycleModel::Propagate", "state");
  const lie::SE2::Element step = lie::SE2::Exp(dt * TwistOf(u));
  out->keys.assign(1, lie::BlockKey{robot, 0});
  out->values.resize(1);
  SetValueInPlace<lie::SE2>(x * step, &out->values[0]);
  out->jacobian = lie::SE2::Adjoint(lie::SE2::Inverse(step));
  out->noise = ProcessNoise(u, dt);
}

void UnicycleModel::Propagate(const lie::CompositeState& state, int robot, const Input& u,
                              double dt, Propagation* out) const {
  Propagate(robot, state.Get<lie::SE2>(lie::BlockKey{robot, 0}), u, dt, out);
}

}  // namespace dclipse::filters
