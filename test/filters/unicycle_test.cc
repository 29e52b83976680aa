// The SE(2) unicycle process model: Jacobians against tangent-space central
// differences at random states, the Propagation it produces, bad input.
#include "filters/unicycle.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "motion_test_util.h"

namespace dclipse::filters {
namespace {

using testing::CentralDifference;
using ::testing::HasSubstr;
using testing::ScaledError;

const UnicycleNoise kNoise{0.03, 0.2, 0.05};

// Inputs whose rotation per step dt * omega spans the Taylor branches (0,
// 1e-7), moderate angles and large ones (up to ~2.9 rad per step).
struct Step {
  UnicycleModel::Input u;
  double dt;
};
const Step kSteps[] = {
    {{0.0, 1.3}, 0.01},  {{1e-5, -0.7}, 0.01}, {{0.4, 2.0}, 0.1},
    {{-3.0, 1.0}, 0.25}, {{2.5, -4.0}, 0.8},   {{-5.8, 3.0}, 0.5},
};

TEST(UnicycleModelTest, StateJacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  const UnicycleModel model(kNoise);
  for (const Step& step : kSteps) {
    for (int trial = 0; trial < 5; ++trial) {
      const lie::SE2::Element x = lie::SE2::Random(rng);
      const lie::SE2::Element x_next = model.Predict(x, step.u, step.dt);
      const Eigen::MatrixXd numeric = CentralDifference(
          [&](const Eigen::VectorXd& xi) -> Eigen::VectorXd {
            return lie::SE2::Minus(model.Predict(lie::SE2::Plus(x, xi), step.u, step.dt), x_next);
          },
          3);
      EXPECT_LT(ScaledError(model.StateJacobian(step.u, step.dt), numeric), 1e-8)
          << "u = " << step.u.transpose() << ", dt = " << step.dt;
    }
  }
}

TEST(UnicycleModelTest, NoiseJacobianMatchesCentralDifferences) {
  std::mt19937 rng(12);
  const UnicycleModel model(kNoise);
  for (const Step& step : kSteps) {
    const lie::SE2::Element x = lie::SE2::Random(rng);
    const lie::SE2::Element x_next = model.Predict(x, step.u, step.dt);
    const Eigen::MatrixXd numeric = CentralDifference(
        [&](const Eigen::VectorXd& w) -> Eigen::VectorXd {
          return lie::SE2::Minus(model.Predict(x, step.u, step.dt, w), x_next);
        },
        3);
    EXPECT_LT(ScaledError(model.NoiseJacobian(step.u, step.dt), numeric), 1e-8)
        << "u = " << step.u.transpose() << ", dt = " << step.dt;
  }
}

TEST(UnicycleModelTest, PropagationHoldsPredictionJacobianAndNoise) {
  std::mt19937 rng(13);
  const UnicycleModel model(kNoise);
  const lie::SE2::Element x = lie::SE2::Random(rng);
  const UnicycleModel::Input u(0.7, 1.5);
  const double dt = 0.05;
  lie::CompositeState state;
  state.Add<lie::SE2>({4, 0}, x);
  for (const Propagation& p : {model.Propagate(4, x, u, dt), model.Propagate(state, 4, u, dt)}) {
    ASSERT_EQ(p.keys.size(), 1u);
    EXPECT_EQ(p.keys[0], (lie::BlockKey{4, 0}));
    ASSERT_EQ(p.values.size(), 1u);
    const auto& value = std::get<lie::GroupValue<lie::SE2>>(p.values[0]).element;
    EXPECT_LT((value - model.Predict(x, u, dt)).norm(), 1e-15);
    EXPECT_LT((p.jacobian - model.StateJacobian(u, dt)).norm(), 1e-15);
    const Eigen::Matrix3d l = model.NoiseJacobian(u, dt);
    const Eigen::Matrix3d q = l * model.InputCovariance() * l.transpose();
    EXPECT_LT((p.noise - q).norm(), 1e-18);
    EXPECT_EQ(p.noise, p.noise.transpose());
  }
  const Eigen::Vector3d variances(0.03 * 0.03, 0.2 * 0.2, 0.05 * 0.05);
  EXPECT_LT((model.InputCovariance().diagonal() - variances).norm(), 1e-18);
}

TEST(UnicycleModelTest, LateralNoiseDefaultsToZero) {
  const UnicycleModel model(UnicycleNoise{0.01, 0.1});
  EXPECT_EQ(model.InputCovariance()(2, 2), 0.0);
}

TEST(UnicycleModelTest, RejectsBadInput) {
  const UnicycleModel model(kNoise);
  const lie::SE2::Element x = lie::SE2::Identity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double dt : {0.0, -0.01, nan, inf}) {
    try {
      model.Propagate(1, x, UnicycleModel::Input(0.1, 1.0), dt);
      ADD_FAILURE() << "dt = " << dt << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("dt must be finite and > 0"));
    }
  }
  for (const UnicycleModel::Input& u :
       {UnicycleModel::Input(nan, 1.0), UnicycleModel::Input(0.0, inf)}) {
    try {
      model.Propagate(1, x, u, 0.01);
      ADD_FAILURE() << "u = " << u.transpose() << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("input u = [omega, v] has non-finite entries"));
    }
  }
  EXPECT_THROW(model.Predict(x, UnicycleModel::Input(0.1, 1.0), 0.0), std::invalid_argument);
  EXPECT_THROW(model.StateJacobian(UnicycleModel::Input(nan, 1.0), 0.1), std::invalid_argument);
  EXPECT_THROW(model.NoiseJacobian(UnicycleModel::Input(0.0, 1.0), -1.0), std::invalid_argument);
  lie::SE2::Element bad = x;
  bad(0, 2) = nan;
  EXPECT_THROW(model.Propagate(1, bad, UnicycleModel::Input(0.1, 1.0), 0.1), std::invalid_argument);
  EXPECT_THROW(UnicycleModel(UnicycleNoise{-0.1, 0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(UnicycleModel(UnicycleNoise{0.1, nan, 0.0}), std::invalid_argument);
  lie::CompositeState state;
  state.Add<lie::SE23>({1, 0}, lie::SE23::Identity());
  EXPECT_THROW(model.Propagate(state, 1, UnicycleModel::Input(0.1, 1.0), 0.1),
               std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::filters
