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

// r = Log(X_hat^-1 X) for a block X and its prediction X_hat, with
// dr/dxi_X = JrInv(r) and dr/dxi_hat = -JrInv(r) Ad(Y^-1), Y = X_hat^-1 X,
// which the factor chains with the prediction's Jacobians (the RMI's).
template <class G>
struct PredictionResidual {
  PredictionResidual(const typename G::Element& predicted, const typename G::Element& x)
      : y(G::Inverse(predicted) * x), r(G::Log(y)) {}

  typename G::Jacobian WrtBlock() const { return G::JrInv(r); }
  typename G::Jacobian WrtPrediction(const typename G::Jacobian& wrt_block) const {
    return -wrt_block * G::Adjoint(G::Inverse(y));
  }

  typename G::Element y;
  typename G::Tangent r;
};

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
    : CopyableFactor({BlockSpec::Of<lie::SE2>(key_p), BlockSpec::Of<lie::SE2>(key_q)},
                     Se2Noise(key_p, key_q, rmi)),
      rmi_(rmi),
      state_jacobian_(rmi.StateJacobian()),
      measurement_(lie::SE2::Log(rmi.delta)) {}

bool RelativeMotion::Evaluate(double const* const* parameters, double* residual,
                              double** jacobians) const {
  const Eigen::Map<const lie::SE2::Element> x_p(parameters[0]);
  const Eigen::Map<const lie::SE2::Element> x_q(parameters[1]);
  const PredictionResidual<lie::SE2> error(rmi_.Predict(x_p), x_q);
  Eigen::Map<lie::SE2::Tangent> residual_out(residual);
  residual_out = error.r;
  if (!lie::AllFinite(error.r)) return false;
  if (jacobians == nullptr) return true;
  const lie::SE2::Jacobian wrt_q = error.WrtBlock();
  if (jacobians[0] != nullptr) {
    MapJacobian<RowMajor3x3>(jacobians[0]) = error.WrtPrediction(wrt_q) * state_jacobian_;
  }
  if (jacobians[1] != nullptr) MapJacobian<RowMajor3x3>(jacobians[1]) = wrt_q;
  return true;
}

ImuRelativeMotion::ImuRelativeMotion(const lie::BlockKey& pose_p, const lie::BlockKey& bias_p,
                                     const lie::BlockKey& pose_q, const ImuRmi& rmi)
    : CopyableFactor({BlockSpec::Of<lie::SE23>(pose_p), BlockSpec::Euclidean(bias_p, 6),
                      BlockSpec::Of<lie::SE23>(pose_q)},
                     ImuNoise(pose_p, bias_p, pose_q, rmi)),
      rmi_(rmi),
      measurement_(lie::SE23::Log(rmi.delta)) {}

bool ImuRelativeMotion::Evaluate(double const* const* parameters, double* residual,
                                 double** jacobians) const {
  const Eigen::Map<const lie::SE23::Element> t_p(parameters[0]);
  const Eigen::Map<const ImuRmi::Bias> b_p(parameters[1]);
  const Eigen::Map<const lie::SE23::Element> t_q(parameters[2]);
  const PredictionResidual<lie::SE23> error(rmi_.PredictPose(t_p, b_p), t_q);
  Eigen::Map<lie::SE23::Tangent> residual_out(residual);
  residual_out = error.r;
  if (!lie::AllFinite(error.r)) return false;
  if (jacobians == nullptr) return true;
  const lie::SE23::Jacobian wrt_q = error.WrtBlock();
  if (jacobians[2] != nullptr) MapJacobian<RowMajor9x9>(jacobians[2]) = wrt_q;
  if (jacobians[0] == nullptr && jacobians[1] == nullptr) return true;
  const lie::SE23::Jacobian wrt_prediction = error.WrtPrediction(wrt_q);
  if (jacobians[0] != nullptr) {
    MapJacobian<RowMajor9x9>(jacobians[0]) = wrt_prediction * rmi_.PoseJacobian(b_p);
  }
  if (jacobians[1] != nullptr) {
    MapJacobian<RowMajor9x6>(jacobians[1]) = wrt_prediction * rmi_.CorrectedBiasJacobian(b_p);
  }
  return true;
}

}  // namespace dclipse::factors
