// The SE_2(3) IMU process model: the increment against the Galilean matrix
// exponential, the closed-form helpers against series and differences, the
// 15x15 state and noise Jacobians against tangent-space central differences
// at random states with large rotations, the Propagation, bad input.
#include "filters/imu.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "lie/coefficients.h"
#include "motion_test_util.h"

namespace dclipse::filters {
namespace {

using testing::BlockwiseError;
using testing::CentralDifference;
using ::testing::HasSubstr;
using testing::ScaledError;

const ImuNoise kNoise{0.01, 0.05, 0.002, 0.02};

// Rotation angles per step spanning the Taylor branches and large values.
const double kAngles[] = {0.0, 1e-7, 1e-3, 0.3, 0.999, 1.001, 1.7, 2.9};

// An input whose rotation over dt is `angle`, with a random specific force
// around hover.
template <class Rng>
ImuModel::Input InputWithAngle(double angle, double dt, Rng& rng) {
  ImuModel::Input u;
  u.head<3>() = (angle / dt) * testing::RandomUnitVector(rng);
  u.tail<3>() = testing::RandomVector<3>(rng, 3.0) + Eigen::Vector3d(0.0, 0.0, 9.8);
  return u;
}

template <class Rng>
ImuState RandomImuState(Rng& rng) {
  ImuState x;
  x.pose = lie::SE23::Random(rng);
  x.bias = testing::RandomVector<6>(rng, 0.1);
  return x;
}

TEST(ImuModelTest, IncrementIsTheGalileanExponential) {
  std::mt19937 rng(21);
  for (double dt : {0.01, 0.5}) {
    for (double angle : kAngles) {
      const ImuModel::Input u = InputWithAngle(angle, dt, rng);
      Eigen::Matrix<double, 5, 5> algebra = Eigen::Matrix<double, 5, 5>::Zero();
      algebra.topLeftCorner<3, 3>() = lie::Skew(dt * u.head<3>());
      algebra.block<3, 1>(0, 3) = dt * u.tail<3>();
      algebra(3, 4) = dt;
      const Eigen::MatrixXd expected = testing::ReferenceMatrixExp(algebra);
      const Eigen::MatrixXd actual = testing::GalileanMatrix(ImuModel::Increment(u, dt), dt);
      EXPECT_LT(ScaledError(actual, expected), 1e-14) << "angle " << angle << ", dt " << dt;
    }
  }
}

TEST(ImuModelTest, ImuComposeIsTheMatrixProductWithGravity) {
  std::mt19937 rng(22);
  const Eigen::Vector3d g(0.1, -0.2, -9.8);
  for (int trial = 0; trial < 10; ++trial) {
    const lie::SE23::Element t = lie::SE23::Random(rng);
    const lie::SE23::Element delta = lie::SE23::Random(rng);
    const double tau = 0.3 * (trial + 1);
    Eigen::Matrix<double, 5, 5> big_g = Eigen::Matrix<double, 5, 5>::Identity();
    big_g.block<3, 1>(0, 3) = tau * g;
    big_g.block<3, 1>(0, 4) = -0.5 * tau * tau * g;
    big_g(3, 4) = -tau;
    Eigen::Matrix<double, 5, 5> d = Eigen::Matrix<double, 5, 5>::Identity();
    d(3, 4) = tau;
    const Eigen::MatrixXd expected = big_g * t * d * delta;
    EXPECT_LT(ScaledError(factors::ImuCompose(t, delta, tau, g), expected), 1e-14);
  }
}

// sum_{m>=1} (-1)^(m+1) 2m t^(m-1) / (2m+4)!, in long double.
long double ReferenceG(long double t) {
  long double sum = 0.0L;
  long double power = 1.0L;        // t^(m-1)
  long double factorial = 720.0L;  // (2m+4)!
  for (int m = 1; m < 60; ++m) {
    const long double term = (m % 2 == 1 ? 1.0L : -1.0L) * 2.0L * m * power / factorial;
    sum += term;
    if (std::fabs(term) < 1e-30L * std::fabs(sum)) break;
    power *= t;
    factorial *= static_cast<long double>((2 * m + 5) * (2 * m + 6));
  }
  return sum;
}

TEST(ImuModelTest, CoefficientGMatchesSeriesOnBothSidesOfItsBranch) {
  for (double theta : {0.0, 1e-8, 1e-4, 0.1, 0.5, 0.9, 0.999999, 1.0, 1.000001, 1.3, 1.999999, 2.0,
                       2.000001, 2.8, 3.14159}) {
    const double t = theta * theta;
    const double expected = static_cast<double>(ReferenceG(t));
    EXPECT_LT(std::fabs(internal::CoefficientG(t) - expected), 5e-14 * std::fabs(expected))
        << "theta " << theta;
  }
}

TEST(ImuModelTest, SecondOrderJacobianMatchesSeries) {
  std::mt19937 rng(23);
  for (double angle : kAngles) {
    const Eigen::Vector3d phi = angle * testing::RandomUnitVector(rng);
    // sum_n Phi^n / (n+2)!
    Eigen::Matrix3d expected = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d term = Eigen::Matrix3d::Identity() / 2.0;
    for (int n = 0; n < 60; ++n) {
      expected += term;
      term = term * lie::Skew(phi) / static_cast<double>(n + 3);
    }
    EXPECT_LT(ScaledError(internal::SecondOrderJacobian(phi), expected), 1e-15)
        << "angle " << angle;
  }
}

TEST(ImuModelTest, SeriesDerivativesMatchCentralDifferencesAndBarfootsQ) {
  std::mt19937 rng(24);
  for (double angle : kAngles) {
    const Eigen::Vector3d phi = angle * testing::RandomUnitVector(rng);
    const Eigen::Vector3d a = testing::RandomVector<3>(rng, 2.0);
    const Eigen::Matrix3d m = internal::JlTimesVectorDerivative(phi, a);
    const Eigen::Matrix3d k = internal::SecondOrderJacobianTimesVectorDerivative(phi, a);
    const Eigen::MatrixXd numeric_m = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return lie::SO3::Jl(phi + d) * a; }, 3);
    const Eigen::MatrixXd numeric_k = CentralDifference(
        [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
          return internal::SecondOrderJacobian(phi + d) * a;
        },
        3);
    EXPECT_LT(ScaledError(m, numeric_m), 1e-9) << "angle " << angle;
    EXPECT_LT(ScaledError(k, numeric_k), 1e-9) << "angle " << angle;
    // d(Jl(phi) a)/dphi = Q(phi, a) - (Jl(phi) a)^ Jl(phi) (left Jacobian of SE(3)).
    const lie::internal::RotationCoefficients coeffs(phi.squaredNorm());
    const Eigen::Matrix3d jl = lie::SO3::Jl(phi);
    const Eigen::Matrix3d expected = lie::SE3::Q(phi, a, coeffs) - lie::Skew(jl * a) * jl;
    EXPECT_LT(ScaledError(m, expected), 1e-14) << "angle " << angle;
  }
}

TEST(ImuModelTest, IncrementJacobianMatchesCentralDifferences) {
  std::mt19937 rng(25);
  for (double dt : {0.005, 0.1, 1.0}) {
    for (double angle : kAngles) {
      const ImuModel::Input u = InputWithAngle(angle, dt, rng);
      const lie::SE23::Element increment = ImuModel::Increment(u, dt);
      const Eigen::MatrixXd numeric = CentralDifference(
          [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
            return lie::SE23::Minus(ImuModel::Increment(u + d, dt), increment);
          },
          6);
      EXPECT_LT(BlockwiseError(ImuModel::IncrementJacobian(u, dt), numeric), 1e-6)
          << "angle " << angle << ", dt " << dt;
    }
  }
}

TEST(ImuModelTest, StateJacobianMatchesCentralDifferences) {
  std::mt19937 rng(26);
  const ImuModel model(kNoise);
  for (double dt : {0.005, 0.2, 1.0}) {
    for (double angle : kAngles) {
      const ImuState x = RandomImuState(rng);
      const ImuModel::Input u = InputWithAngle(angle, dt, rng);
      const ImuState next = model.Predict(x, u, dt);
      const Eigen::MatrixXd numeric = CentralDifference(
          [&](const Eigen::VectorXd& xi) -> Eigen::VectorXd {
            return testing::ImuMinus(model.Predict(testing::ImuPlus(x, xi), u, dt), next);
          },
          15);
      const ImuModel::Matrix15 a = model.StateJacobian(x, u, dt);
      // Differences of states of unit size resolve ~1e-10 absolutely: the
      // dt^3 blocks at small dt are checked exactly by
      // IncrementJacobianMatchesCentralDifferences.
      EXPECT_LT(BlockwiseError(a, numeric, 1e-3), 1e-6) << "angle " << angle << ", dt " << dt;
      // The bias coupling is the negated input Jacobian, the bias rows identity.
      const ImuModel::InputJacobian j = ImuModel::IncrementJacobian(u - x.bias, dt);
      EXPECT_TRUE((a.topRightCorner<9, 6>() + j).isZero(0.0));
      EXPECT_TRUE((a.bottomLeftCorner<6, 9>().isZero(0.0)));
      EXPECT_TRUE((a.bottomRightCorner<6, 6>().isIdentity(0.0)));
    }
  }
}

TEST(ImuModelTest, NoiseJacobianMatchesCentralDifferences) {
  std::mt19937 rng(27);
  const ImuModel model(kNoise);
  for (double dt : {0.005, 0.2, 1.0}) {
    for (double angle : kAngles) {
      const ImuState x = RandomImuState(rng);
      const ImuModel::Input u = InputWithAngle(angle, dt, rng);
      const ImuState next = model.Predict(x, u, dt);
      const Eigen::MatrixXd numeric = CentralDifference(
          [&](const Eigen::VectorXd& w) -> Eigen::VectorXd {
            return testing::ImuMinus(model.Predict(x, u, dt, w), next);
          },
          12);
      EXPECT_LT(BlockwiseError(model.NoiseJacobian(x, u, dt), numeric, 1e-3), 1e-6)
          << "angle " << angle << ", dt " << dt;
    }
  }
}

TEST(ImuModelTest, DiscreteNoiseFromDensities) {
  const ImuModel model(kNoise);
  const double dt = 0.004;
  const ImuModel::DiscreteNoiseMatrix qd = model.DiscreteNoise(dt);
  EXPECT_TRUE(qd.isDiagonal());
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(qd(i, i), 0.01 * 0.01 / dt);
    EXPECT_DOUBLE_EQ(qd(3 + i, 3 + i), 0.05 * 0.05 / dt);
    EXPECT_DOUBLE_EQ(qd(6 + i, 6 + i), 0.002 * 0.002 * dt);
    EXPECT_DOUBLE_EQ(qd(9 + i, 9 + i), 0.02 * 0.02 * dt);
  }
}

TEST(ImuModelTest, PropagationHoldsPredictionJacobianAndNoise) {
  std::mt19937 rng(28);
  const Eigen::Vector3d gravity(0.0, 0.0, -9.81);
  const ImuModel model(kNoise, gravity);
  const ImuState x = RandomImuState(rng);
  const ImuModel::Input u = InputWithAngle(0.02, 0.01, rng);
  const double dt = 0.01;
  lie::CompositeState state;
  state.Add<lie::SE23>({2, 0}, x.pose);
  state.Add<lie::EuclideanX>({2, 1}, x.bias);
  const ImuModel::NoiseJacobianMatrix l = model.NoiseJacobian(x, u, dt);
  const ImuModel::Matrix15 q = l * model.DiscreteNoise(dt) * l.transpose();
  for (const Propagation& p : {model.Propagate(2, x, u, dt), model.Propagate(state, 2, u, dt)}) {
    ASSERT_EQ(p.keys.size(), 2u);
    EXPECT_EQ(p.keys[0], (lie::BlockKey{2, 0}));
    EXPECT_EQ(p.keys[1], (lie::BlockKey{2, 1}));
    const ImuState next = model.Predict(x, u, dt);
    EXPECT_EQ(std::get<lie::GroupValue<lie::SE23>>(p.values[0]).element, next.pose);
    EXPECT_EQ(std::get<lie::GroupValue<lie::EuclideanX>>(p.values[1]).element,
              Eigen::VectorXd(next.bias));
    EXPECT_EQ(p.jacobian, model.StateJacobian(x, u, dt));
    EXPECT_LT((p.noise - q).cwiseAbs().maxCoeff(), 1e-15 * q.cwiseAbs().maxCoeff());
    EXPECT_EQ(p.noise, p.noise.transpose());
    EXPECT_EQ(p.noise, model.ProcessNoise(x, u, dt));
  }
  EXPECT_EQ(model.gravity(), gravity);
  EXPECT_EQ(factors::DefaultGravity(), Eigen::Vector3d(0.0, 0.0, -9.80665));
}

// The overload that writes into a Propagation gives the same propagation as
// the one that returns it, whatever the Propagation held before (another
// model's, or this one's from the previous step, whose storage it reuses).
TEST(ImuModelTest, PropagateIntoReusedPropagationEqualsReturnedOne) {
  std::mt19937 rng(29);
  const ImuModel model(kNoise);
  lie::CompositeState state;
  state.Add<lie::SE23>({4, 0}, lie::SE23::Identity());
  state.Add<lie::EuclideanX>({4, 1}, Eigen::VectorXd::Zero(6));
  Propagation reused{{{1, 0}},
                     {lie::GroupValue<lie::SE2>{lie::SE2::Identity()}},
                     Eigen::MatrixXd::Identity(3, 3),
                     Eigen::MatrixXd::Identity(3, 3)};
  for (int step = 0; step < 3; ++step) {
    const ImuState x = RandomImuState(rng);
    state.Set<lie::SE23>({4, 0}, x.pose);
    state.Set<lie::EuclideanX>({4, 1}, Eigen::VectorXd(x.bias));
    const ImuModel::Input u = InputWithAngle(0.3, 0.01, rng);
    const Propagation expected = model.Propagate(4, x, u, 0.01);
    const double* jacobian_storage = reused.jacobian.data();
    model.Propagate(state, 4, u, 0.01, &reused);
    if (step > 0) {
      EXPECT_EQ(reused.jacobian.data(), jacobian_storage);
    }
    ASSERT_EQ(reused.keys.size(), 2u);
    EXPECT_EQ(reused.keys[0], (lie::BlockKey{4, 0}));
    EXPECT_EQ(reused.keys[1], (lie::BlockKey{4, 1}));
    testing::ExpectSamePropagation(reused, expected);
  }
}

TEST(ImuModelTest, RejectsBadInput) {
  const ImuModel model(kNoise);
  const ImuState x;
  const ImuModel::Input u = ImuModel::Input::Constant(0.1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double dt : {0.0, -0.01, nan, inf}) {
    try {
      model.Propagate(1, x, u, dt);
      ADD_FAILURE() << "dt = " << dt << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("dt must be finite and > 0"));
    }
  }
  for (int i = 0; i < 6; ++i) {
    ImuModel::Input bad = u;
    bad(i) = i % 2 == 0 ? nan : -inf;
    try {
      model.Propagate(1, x, bad, 0.01);
      ADD_FAILURE() << "u = " << bad.transpose() << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("input u = [gyro; accel] has non-finite entries"));
    }
  }
  ImuState bad_state;
  bad_state.bias(3) = nan;
  EXPECT_THROW(model.Predict(bad_state, u, 0.01), std::invalid_argument);
  EXPECT_THROW(model.StateJacobian(x, u, 0.0), std::invalid_argument);
  EXPECT_THROW(model.NoiseJacobian(x, u, -1.0), std::invalid_argument);
  EXPECT_THROW(ImuModel::Increment(u, 0.0), std::invalid_argument);
  EXPECT_THROW(ImuModel(ImuNoise{0.1, -1.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(ImuModel(kNoise, Eigen::Vector3d(0.0, nan, 0.0)), std::invalid_argument);
  lie::CompositeState state;
  state.Add<lie::SE23>({1, 0}, lie::SE23::Identity());
  state.Add<lie::EuclideanX>({1, 1}, Eigen::VectorXd::Zero(3));
  try {
    model.Propagate(state, 1, u, 0.01);
    ADD_FAILURE() << "3-vector bias accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("must have 6 entries"));
  }
}

}  // namespace
}  // namespace dclipse::filters
