#include "factors/relative_motion.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "factors/validation.h"
#include "lie/matrix_checks.h"

namespace dclipse::factors {
namespace {

using RowMajor9x9 = Eigen::Matrix<double, 9, 9, Eigen::RowMajor>;
using RowMajor9x6 = Eigen::Matrix<double, 9, 6, Eigen::RowMajor>;
using RowMajor3x3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// A writable view of a row-major Jacobian buffer.
template <class Matrix>
Eigen::Map<Matrix> MapJacobian(double* data) {
  return Eigen::Map<Matrix>(data);
}

void RequireDistinct(const lie::BlockKey& a, const lie::BlockKey& b, const std::string& factor) {
  if (a == b) {
    throw std::invalid_argument(factor + ": blocks must be distinct, got " + lie::ToString(a) +
                                " twice");
  }
}

void RequireDuration(double duration, const std::string& factor) {
  if (!std::isfinite(duration) || duration < 0.0) {
    throw std::invalid_argument(factor + ": RMI duration must be finite and >= 0, got " +
                                std::to_string(duration));
  }
}

NoiseModel Se2Noise(const lie::BlockKey& key_p, const lie::BlockKey& key_q, const Se2Rmi& rmi) {
  const std::string name = "RelativeMotion";
  RequireDistinct(key_p, key_q, name);
  RequireDuration(rmi.duration, name);
  internal::RequireFinite(rmi.delta, name, "RMI delta");
  return NoiseModel::FromCovariance(rmi.covariance, name + ": RMI covariance");
}

NoiseModel ImuNoise(const lie::BlockKey& pose_p, const lie::BlockKey& bias_p,
                    const lie::BlockKey& pose_q, const ImuRmi& rmi) {
  const std::string name = "ImuRelativeMotion";
  RequireDistinct(pose_p, pose_q, name);
  RequireDistinct(pose_p, bias_p, name);
  RequireDistinct(bias_p, pose_q, name);
  RequireDuration(rmi.duration, name);
  internal::RequireFinite(rmi.delta, name, "RMI delta");
  internal::RequireFinite(rmi.bias_jacobian, name, "RMI bias Jacobian");
  internal::RequireFinite(rmi.bias, name, "RMI bias");
  internal::RequireFinite(rmi.gravity, name, "RMI gravity");
  return NoiseModel::FromCovariance(rmi.covariance.topLeftCorner<9, 9>(),
                                    name + ": RMI navigation covariance");
}

}  // namespace

Eigen::Matrix3d Se2Rmi::StateJacobian() const {
  return lie::SE2::Adjoint(lie::SE2::Inverse(delta));
}

lie::SE23::Element ImuRmi::CorrectedDelta(const Bias& b) const {
  return delta * lie::SE23::Exp(bias_jacobian * (b - bias));
}

lie::SE23::Element ImuRmi::PredictPose(const lie::SE23::Element& t_p, const Bias& b_p) const {
  return ImuCompose(t_p, CorrectedDelta(b_p), duration, gravity);
}

ImuRmi::Matrix9 ImuRmi::PoseJacobian(const Bias& b_p) const {
  return ImuComposeJacobian(CorrectedDelta(b_p), duration);
}

ImuRmi::BiasJacobian ImuRmi::CorrectedBiasJacobian(const Bias& b_p) const {
  return lie::SE23::Jr(bias_jacobian * (b_p - bias)) * bias_jacobian;
}

lie::SE23::Element ImuCompose(const lie::SE23::Element& t, const lie::SE23::Element& delta,
                              double tau, const Eigen::Vector3d& gravity) {
  const Eigen::Matrix3d c = t.topLeftCorner<3, 3>();
  const Eigen::Vector3d v = t.block<3, 1>(0, 3);
  const Eigen::Vector3d r = t.block<3, 1>(0, 4);
  lie::SE23::Element out = lie::SE23::Identity();
  out.topLeftCorner<3, 3>() = c * delta.topLeftCorner<3, 3>();
  out.block<3, 1>(0, 3) = v + tau * gravity + c * delta.block<3, 1>(0, 3);
  out.block<3, 1>(0, 4) = r + tau * v + (0.5 * tau * tau) * gravity + c * delta.block<3, 1>(0, 4);
  return out;
}

Eigen::Matrix<double, 9, 9> ImuComposeJacobian(const lie::SE23::Element& delta, double tau) {
  Eigen::Matrix<double, 9, 9> jacobian = lie::SE23::Adjoint(lie::SE23::Inverse(delta));
  // Ad(Delta^-1) Gamma(tau): Gamma adds tau times the position column block
  // (which is [0; 0; C^T]) to the velocity columns.
  jacobian.block<3, 3>(6, 3) += tau * jacobian.block<3, 3>(6, 6);
  return jacobian;
}

RelativeMotion::RelativeMotion(const lie::BlockKey& key_p, const lie::BlockKey& key_q,
                               const Se2Rmi& rmi)
    : Factor({BlockSpec::Of<lie::SE2>(key_p), BlockSpec::Of<lie::SE2>(key_q)},
             Se2Noise(key_p, key_q, rmi)),
      rmi_(rmi),
      delta_inverse_(lie::SE2::Inverse(rmi.delta)) {}

bool RelativeMotion::Evaluate(double const* const* parameters, double* residual,
                              double** jacobians) const {
  const Eigen::Map<const lie::SE2::Element> x_p(parameters[0]);
  const Eigen::Map<const lie::SE2::Element> x_q(parameters[1]);
  const lie::SE2::Element relative = lie::SE2::Inverse(x_p) * x_q;  // X_p^-1 X_q
  const lie::SE2::Tangent r = lie::SE2::Log(delta_inverse_ * relative);
  Eigen::Map<lie::SE2::Tangent> residual_out(residual);
  residual_out = r;
  if (!lie::AllFinite(r)) return false;
  if (jacobians == nullptr) return true;
  const lie::SE2::Jacobian jr_inv = lie::SE2::JrInv(r);
  if (jacobians[0] != nullptr) {
    MapJacobian<RowMajor3x3>(jacobians[0]) =
        -jr_inv * lie::SE2::Adjoint(lie::SE2::Inverse(relative));
  }
  if (jacobians[1] != nullptr) MapJacobian<RowMajor3x3>(jacobians[1]) = jr_inv;
  return true;
}

Eigen::VectorXd RelativeMotion::measurement() const { return lie::SE2::Log(rmi_.delta); }

ImuRelativeMotion::ImuRelativeMotion(const lie::BlockKey& pose_p, const lie::BlockKey& bias_p,
                                     const lie::BlockKey& pose_q, const ImuRmi& rmi)
    : Factor({BlockSpec::Of<lie::SE23>(pose_p), BlockSpec::Euclidean(bias_p, 6),
              BlockSpec::Of<lie::SE23>(pose_q)},
             ImuNoise(pose_p, bias_p, pose_q, rmi)),
      rmi_(rmi) {}

bool ImuRelativeMotion::Evaluate(double const* const* parameters, double* residual,
                                 double** jacobians) const {
  const Eigen::Map<const lie::SE23::Element> t_p(parameters[0]);
  const Eigen::Map<const ImuRmi::Bias> b_p(parameters[1]);
  const Eigen::Map<const lie::SE23::Element> t_q(parameters[2]);
  const ImuRmi::Bias bias_offset = b_p - rmi_.bias;
  const lie::SE23::Tangent correction = rmi_.bias_jacobian * bias_offset;
  const lie::SE23::Element corrected = rmi_.delta * lie::SE23::Exp(correction);
  const lie::SE23::Element predicted = ImuCompose(t_p, corrected, rmi_.duration, rmi_.gravity);
  const lie::SE23::Element y = lie::SE23::Inverse(predicted) * t_q;
  const lie::SE23::Tangent r = lie::SE23::Log(y);
  Eigen::Map<lie::SE23::Tangent> residual_out(residual);
  residual_out = r;
  if (!lie::AllFinite(r)) return false;
  if (jacobians == nullptr) return true;
  const lie::SE23::Jacobian jr_inv = lie::SE23::JrInv(r);
  if (jacobians[2] != nullptr) MapJacobian<RowMajor9x9>(jacobians[2]) = jr_inv;
  if (jacobians[0] == nullptr && jacobians[1] == nullptr) return true;
  const lie::SE23::Jacobian minus_jr_inv_ad = -jr_inv * lie::SE23::Adjoint(lie::SE23::Inverse(y));
  if (jacobians[0] != nullptr) {
    MapJacobian<RowMajor9x9>(jacobians[0]) =
        minus_jr_inv_ad * ImuComposeJacobian(corrected, rmi_.duration);
  }
  if (jacobians[1] != nullptr) {
    MapJacobian<RowMajor9x6>(jacobians[1]) =
        minus_jr_inv_ad * lie::SE23::Jr(correction) * rmi_.bias_jacobian;
  }
  return true;
}

Eigen::VectorXd ImuRelativeMotion::measurement() const { return lie::SE23::Log(rmi_.delta); }

}  // namespace dclipse::factors
