// Preintegration: an RMI applied once gives the mean and covariance of
// step-by-step dead reckoning with the process model, for SE(2) and for
// SE_2(3) with its bias block; the IMU bias Jacobian and the Jacobians of
// ApplyRmi against central differences; the first-order bias correction;
// Reset, the zero RMI, bad input.
#include "filters/preintegration.h"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "motion_test_util.h"

namespace dclipse::filters {
namespace {

using testing::BlockwiseError;
using testing::CentralDifference;
using ::testing::HasSubstr;
using testing::ScaledError;

const UnicycleNoise kUnicycleNoise{0.02, 0.1, 0.03};
const ImuNoise kImuNoise{0.01, 0.05, 0.002, 0.02};

struct UnicycleStep {
  UnicycleModel::Input u;
  double dt;
};

// Inputs turning through several full revolutions, with jittered steps.
template <class Rng>
std::vector<UnicycleStep> UnicycleInputs(int n, Rng& rng) {
  std::uniform_real_distribution<double> dt(0.005, 0.03);
  std::normal_distribution<double> normal;
  std::vector<UnicycleStep> steps;
  for (int k = 0; k < n; ++k) {
    steps.push_back(
        {UnicycleModel::Input(3.0 * std::sin(0.05 * k) + normal(rng), 1.5 + 0.5 * normal(rng)),
         dt(rng)});
  }
  return steps;
}

struct ImuStep {
  ImuModel::Input u;
  double dt;
};

// A tumbling, accelerating trajectory: rotation of several radians.
template <class Rng>
std::vector<ImuStep> ImuInputs(int n, Rng& rng) {
  std::uniform_real_distribution<double> dt(0.002, 0.01);
  std::vector<ImuStep> steps;
  for (int k = 0; k < n; ++k) {
    ImuModel::Input u;
    u.head<3>() = Eigen::Vector3d(2.0 * std::sin(0.03 * k), 1.5, -1.0 * std::cos(0.02 * k)) +
                  testing::RandomVector<3>(rng, 0.3);
    u.tail<3>() = Eigen::Vector3d(1.0, -0.5, 9.8) + testing::RandomVector<3>(rng, 2.0);
    steps.push_back({u, dt(rng)});
  }
  return steps;
}

ImuModel::Bias TestBias() {
  ImuModel::Bias b;
  b << 0.02, -0.01, 0.03, 0.2, -0.1, 0.15;
  return b;
}

TEST(UnicyclePreintegratorTest, RmiEqualsStepByStepDeadReckoning) {
  std::mt19937 rng(31);
  const UnicycleModel model(kUnicycleNoise);
  const std::vector<UnicycleStep> steps = UnicycleInputs(400, rng);
  const lie::SE2::Element x0 = lie::SE2::Random(rng);
  const Eigen::Matrix3d p0 = testing::RandomCovariance(3, 0.1, rng);

  lie::SE2::Element x = x0;
  Eigen::Matrix3d p = p0;
  UnicyclePreintegrator preintegrator(model, 2.5);
  double duration = 0.0;
  for (const UnicycleStep& step : steps) {
    const Propagation prop = model.Propagate(7, x, step.u, step.dt);
    x = std::get<lie::GroupValue<lie::SE2>>(prop.values[0]).element;
    p = prop.jacobian * p * prop.jacobian.transpose() + prop.noise;
    preintegrator.Integrate(step.u, step.dt);
    duration += step.dt;
  }
  const Se2Rmi& rmi = preintegrator.rmi();
  EXPECT_EQ(preintegrator.num_steps(), 400);
  EXPECT_DOUBLE_EQ(rmi.start_time, 2.5);
  EXPECT_NEAR(rmi.duration, duration, 1e-12);
  EXPECT_NEAR(rmi.end_time(), 2.5 + duration, 1e-12);

  const Propagation applied = ApplyRmi(7, x0, rmi);
  ASSERT_EQ(applied.keys, std::vector<lie::BlockKey>{(lie::BlockKey{7, 0})});
  const lie::SE2::Element x_rmi = std::get<lie::GroupValue<lie::SE2>>(applied.values[0]).element;
  const Eigen::MatrixXd p_rmi =
      applied.jacobian * p0 * applied.jacobian.transpose() + applied.noise;
  EXPECT_LT(lie::SE2::Minus(x_rmi, x).norm(), 1e-9);
  EXPECT_LT(ScaledError(p_rmi, p), 1e-9) << p_rmi << "\n\n" << p;
}

TEST(ImuPreintegratorTest, RmiEqualsStepByStepDeadReckoningIncludingBiasBlock) {
  std::mt19937 rng(32);
  const ImuModel model(kImuNoise);
  const std::vector<ImuStep> steps = ImuInputs(400, rng);
  ImuState x0;
  x0.pose = lie::SE23::Random(rng);
  x0.bias = TestBias();
  const Eigen::MatrixXd p0 = testing::RandomCovariance(15, 0.01, rng);

  ImuState x = x0;
  Eigen::MatrixXd p = p0;
  ImuPreintegrator preintegrator(model, x0.bias, 1.0);
  for (const ImuStep& step : steps) {
    const Propagation prop = model.Propagate(3, x, step.u, step.dt);
    x.pose = std::get<lie::GroupValue<lie::SE23>>(prop.values[0]).element;
    x.bias = std::get<lie::GroupValue<lie::EuclideanX>>(prop.values[1]).element;
    p = prop.jacobian * p * prop.jacobian.transpose() + prop.noise;
    preintegrator.Integrate(step.u, step.dt);
  }
  const ImuRmi& rmi = preintegrator.rmi();
  // The trajectory really rotates a lot.
  EXPECT_GT(lie::SO3::Log(rmi.delta.topLeftCorner<3, 3>()).norm(), 1.0);

  const Propagation applied = ApplyRmi(3, x0, rmi);
  ASSERT_EQ(applied.keys.size(), 2u);
  ImuState x_rmi;
  x_rmi.pose = std::get<lie::GroupValue<lie::SE23>>(applied.values[0]).element;
  x_rmi.bias = std::get<lie::GroupValue<lie::EuclideanX>>(applied.values[1]).element;
  const Eigen::MatrixXd p_rmi =
      applied.jacobian * p0 * applied.jacobian.transpose() + applied.noise;
  EXPECT_LT(testing::ImuMinus(x_rmi, x).norm(), 1e-9);
  EXPECT_LT(ScaledError(p_rmi, p), 1e-9);
  // Block by block, so that the small bias-walk blocks are checked too.
  EXPECT_LT(BlockwiseError(p_rmi, p), 1e-9);
}

TEST(ImuPreintegratorTest, BiasJacobianMatchesCentralDifferences) {
  std::mt19937 rng(33);
  const ImuModel model(kImuNoise);
  const std::vector<ImuStep> steps = ImuInputs(200, rng);
  const ImuModel::Bias bias = TestBias();
  auto preintegrate = [&](const ImuModel::Bias& b) {
    ImuPreintegrator preintegrator(model, b);
    for (const ImuStep& step : steps) preintegrator.Integrate(step.u, step.dt);
    return preintegrator.rmi();
  };
  const ImuRmi rmi = preintegrate(bias);
  const Eigen::MatrixXd numeric = CentralDifference(
      [&](const Eigen::VectorXd& db) -> Eigen::VectorXd {
        return lie::SE23::Minus(preintegrate(bias + db).delta, rmi.delta);
      },
      6);
  EXPECT_LT(BlockwiseError(rmi.bias_jacobian, numeric), 1e-6);
}

TEST(ImuPreintegratorTest, BiasCorrectionIsSecondOrderAccurate) {
  std::mt19937 rng(34);
  const ImuModel model(kImuNoise);
  const std::vector<ImuStep> steps = ImuInputs(200, rng);
  const ImuModel::Bias bias = TestBias();
  ImuState x_p;
  x_p.pose = lie::SE23::Random(rng);
  ImuPreintegrator linearized(model, bias);
  for (const ImuStep& step : steps) linearized.Integrate(step.u, step.dt);
  const ImuModel::Bias direction = testing::RandomVector<6>(rng, 0.02);
  std::vector<double> errors;
  for (double scale : {1.0, 0.5, 0.25}) {
    x_p.bias = bias + scale * direction;
    ImuPreintegrator exact(model, x_p.bias);
    for (const ImuStep& step : steps) exact.Integrate(step.u, step.dt);
    const lie::SE23::Element corrected = linearized.rmi().PredictPose(x_p.pose, x_p.bias);
    const lie::SE23::Element reference = exact.rmi().PredictPose(x_p.pose, x_p.bias);
    errors.push_back(lie::SE23::Minus(corrected, reference).norm());
    // Uncorrected, the error is first order and much larger.
    const lie::SE23::Element uncorrected = factors::ImuCompose(
        x_p.pose, linearized.rmi().delta, linearized.rmi().duration, linearized.rmi().gravity);
    EXPECT_GT(lie::SE23::Minus(uncorrected, reference).norm(), 10.0 * errors.back());
  }
  EXPECT_NEAR(errors[0] / errors[1], 4.0, 0.4);
  EXPECT_NEAR(errors[1] / errors[2], 4.0, 0.4);
}

TEST(ApplyRmiTest, ImuJacobianMatchesCentralDifferencesAwayFromLinearizationBias) {
  std::mt19937 rng(35);
  const ImuModel model(kImuNoise);
  const std::vector<ImuStep> steps = ImuInputs(150, rng);
  ImuPreintegrator preintegrator(model, TestBias());
  for (const ImuStep& step : steps) preintegrator.Integrate(step.u, step.dt);
  const ImuRmi& rmi = preintegrator.rmi();
  for (int trial = 0; trial < 5; ++trial) {
    ImuState x_p;
    x_p.pose = lie::SE23::Random(rng);
    x_p.bias = TestBias() + testing::RandomVector<6>(rng, 0.1);
    const Propagation prop = ApplyRmi(5, x_p, rmi);
    ImuState x_q;
    x_q.pose = std::get<lie::GroupValue<lie::SE23>>(prop.values[0]).element;
    x_q.bias = std::get<lie::GroupValue<lie::EuclideanX>>(prop.values[1]).element;
    const Eigen::MatrixXd numeric = CentralDifference(
        [&](const Eigen::VectorXd& xi) -> Eigen::VectorXd {
          const ImuState perturbed = testing::ImuPlus(x_p, xi);
          ImuState out;
          out.pose = rmi.PredictPose(perturbed.pose, perturbed.bias);
          out.bias = perturbed.bias;
          return testing::ImuMinus(out, x_q);
        },
        15);
    EXPECT_LT(BlockwiseError(prop.jacobian, numeric), 1e-6);
    EXPECT_EQ(prop.noise, Eigen::MatrixXd(rmi.covariance));
  }
}

TEST(ApplyRmiTest, Se2JacobianMatchesCentralDifferences) {
  std::mt19937 rng(36);
  const UnicycleModel model(kUnicycleNoise);
  UnicyclePreintegrator preintegrator(model);
  for (const UnicycleStep& step : UnicycleInputs(100, rng)) {
    preintegrator.Integrate(step.u, step.dt);
  }
  const lie::SE2::Element x_p = lie::SE2::Random(rng);
  lie::CompositeState state;
  state.Add<lie::SE2>({2, 0}, x_p);
  const Propagation prop = ApplyRmi(state, 2, preintegrator.rmi());
  const lie::SE2::Element x_q = std::get<lie::GroupValue<lie::SE2>>(prop.values[0]).element;
  const Eigen::MatrixXd numeric = CentralDifference(
      [&](const Eigen::VectorXd& xi) -> Eigen::VectorXd {
        return lie::SE2::Minus(preintegrator.rmi().Predict(lie::SE2::Plus(x_p, xi)), x_q);
      },
      3);
  EXPECT_LT(ScaledError(prop.jacobian, numeric), 1e-8);
}

// The Propagation* overloads of the unicycle model's step and of ApplyRmi
// (planar and IMU) give the returned propagation, whatever the reused one
// held before (another shape's, or the same shape's, whose storage a step
// keeps), and leave it as it was when they refuse the step.
TEST(ApplyRmiTest, IntoAReusedPropagationEqualsTheReturnedOne) {
  std::mt19937 rng(38);
  const UnicycleModel unicycle(kUnicycleNoise);
  UnicyclePreintegrator planar(unicycle);
  for (const UnicycleStep& step : UnicycleInputs(20, rng)) planar.Integrate(step.u, step.dt);
  const ImuModel imu(kImuNoise);
  ImuPreintegrator inertial(imu, TestBias());
  for (const ImuStep& step : ImuInputs(20, rng)) inertial.Integrate(step.u, step.dt);
  ImuState imu_state;
  imu_state.pose = lie::SE23::Random(rng);
  imu_state.bias = TestBias();

  Propagation reused;
  for (int round = 0; round < 2; ++round) {
    ApplyRmi(5, imu_state, inertial.rmi(), &reused);
    testing::ExpectSamePropagation(reused, ApplyRmi(5, imu_state, inertial.rmi()));

    const lie::SE2::Element x = lie::SE2::Random(rng);
    const UnicycleModel::Input u(0.4, 1.2);
    unicycle.Propagate(3, x, u, 0.02, &reused);
    testing::ExpectSamePropagation(reused, unicycle.Propagate(3, x, u, 0.02));
    const double* storage = reused.jacobian.data();
    ApplyRmi(3, x, planar.rmi(), &reused);
    testing::ExpectSamePropagation(reused, ApplyRmi(3, x, planar.rmi()));
    EXPECT_EQ(reused.jacobian.data(), storage);  // the same 3 x 3: kept

    const Propagation before = reused;
    EXPECT_THROW(unicycle.Propagate(3, x, u, 0.0, &reused), std::invalid_argument);
    testing::ExpectSamePropagation(reused, before);
    lie::SE2::Element bad = x;
    bad(0, 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(ApplyRmi(3, bad, planar.rmi(), &reused), std::invalid_argument);
    testing::ExpectSamePropagation(reused, before);
    ImuState bad_imu = imu_state;
    bad_imu.bias(0) = std::numeric_limits<double>::infinity();
    EXPECT_THROW(ApplyRmi(5, bad_imu, inertial.rmi(), &reused), std::invalid_argument);
    testing::ExpectSamePropagation(reused, before);
  }
}

TEST(PreintegratorTest, ConsecutiveRmisComposeToTheWholeInterval) {
  std::mt19937 rng(37);
  // SE(2): applying [p, m] then [m, q] equals [p, q].
  const UnicycleModel unicycle(kUnicycleNoise);
  const std::vector<UnicycleStep> steps2 = UnicycleInputs(100, rng);
  UnicyclePreintegrator whole(unicycle, 0.0);
  UnicyclePreintegrator part(unicycle, 0.0);
  const lie::SE2::Element x0 = lie::SE2::Random(rng);
  lie::SE2::Element x = x0;
  Eigen::MatrixXd p = Eigen::Matrix3d::Zero();
  double t = 0.0;
  for (size_t k = 0; k < steps2.size(); ++k) {
    whole.Integrate(steps2[k].u, steps2[k].dt);
    part.Integrate(steps2[k].u, steps2[k].dt);
    t += steps2[k].dt;
    if (k == 40 || k + 1 == steps2.size()) {
      const Propagation prop = ApplyRmi(1, x, part.rmi());
      x = std::get<lie::GroupValue<lie::SE2>>(prop.values[0]).element;
      p = prop.jacobian * p * prop.jacobian.transpose() + prop.noise;
      part.Reset(t);
      EXPECT_EQ(part.num_steps(), 0);
      EXPECT_EQ(part.rmi().delta, lie::SE2::Identity());
      EXPECT_EQ(part.rmi().covariance, Eigen::Matrix3d::Zero());
      EXPECT_EQ(part.rmi().start_time, t);
    }
  }
  EXPECT_LT(lie::SE2::Minus(whole.rmi().Predict(x0), x).norm(), 1e-10);
  EXPECT_LT(ScaledError(p, whole.rmi().covariance), 1e-10);

  // SE_2(3), with the same linearization bias in both parts.
  const ImuModel imu(kImuNoise);
  const std::vector<ImuStep> steps3 = ImuInputs(100, rng);
  ImuPreintegrator imu_whole(imu, TestBias());
  ImuPreintegrator imu_part(imu, TestBias());
  ImuState y0;
  y0.pose = lie::SE23::Random(rng);
  y0.bias = TestBias();
  ImuState y = y0;
  Eigen::MatrixXd py = Eigen::MatrixXd::Zero(15, 15);
  for (size_t k = 0; k < steps3.size(); ++k) {
    imu_whole.Integrate(steps3[k].u, steps3[k].dt);
    imu_part.Integrate(steps3[k].u, steps3[k].dt);
    if (k == 60 || k + 1 == steps3.size()) {
      const Propagation prop = ApplyRmi(1, y, imu_part.rmi());
      y.pose = std::get<lie::GroupValue<lie::SE23>>(prop.values[0]).element;
      py = prop.jacobian * py * prop.jacobian.transpose() + prop.noise;
      imu_part.Reset(TestBias(), 0.0);
      EXPECT_EQ(imu_part.rmi().bias_jacobian, ImuRmi::BiasJacobian::Zero());
      EXPECT_EQ(imu_part.rmi().duration, 0.0);
    }
  }
  EXPECT_LT(lie::SE23::Minus(imu_whole.rmi().PredictPose(y0.pose, y0.bias), y.pose).norm(), 1e-10);
  EXPECT_LT(BlockwiseError(py, imu_whole.rmi().covariance), 1e-9);
}

TEST(PreintegratorTest, ZeroRmiCarriesNoMotionAndARandomWalkCovariance) {
  const Se2Rmi zero2 = UnicyclePreintegrator::Zero(3.0, 0.5, Eigen::Vector3d(0.1, 2.0, 3.0));
  EXPECT_EQ(zero2.delta, lie::SE2::Identity());
  EXPECT_EQ(zero2.start_time, 3.0);
  EXPECT_EQ(zero2.duration, 0.5);
  EXPECT_EQ(zero2.covariance, Eigen::Vector3d(0.05, 1.0, 1.5).asDiagonal().toDenseMatrix());
  std::mt19937 rng(38);
  const lie::SE2::Element x = lie::SE2::Random(rng);
  const Propagation prop2 = ApplyRmi(1, x, zero2);
  EXPECT_EQ(std::get<lie::GroupValue<lie::SE2>>(prop2.values[0]).element, x);
  EXPECT_EQ(prop2.jacobian, Eigen::MatrixXd::Identity(3, 3));

  ImuPreintegrator::VarianceRate rate;
  rate << 1e-2, 1e-2, 1e-2, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4;
  const Eigen::Vector3d g = factors::DefaultGravity();
  const double dt = 0.4;
  const ImuRmi zero3 = ImuPreintegrator::Zero(1.0, dt, rate);
  EXPECT_EQ(zero3.delta, lie::SE23::Identity());
  EXPECT_EQ(zero3.bias_jacobian, ImuRmi::BiasJacobian::Zero());
  EXPECT_EQ(zero3.gravity, g);
  EXPECT_EQ(zero3.covariance, (dt * rate).asDiagonal().toDenseMatrix());
  ImuState y;
  y.pose = lie::SE23::Random(rng);
  y.bias = TestBias();
  const Propagation prop3 = ApplyRmi(1, y, zero3);
  const lie::SE23::Element t = std::get<lie::GroupValue<lie::SE23>>(prop3.values[0]).element;
  // Gravity only: free fall from the current velocity.
  EXPECT_TRUE((t.topLeftCorner<3, 3>() - y.pose.topLeftCorner<3, 3>()).isZero(0.0));
  EXPECT_LT((t.block<3, 1>(0, 3) - (y.pose.block<3, 1>(0, 3) + dt * g)).norm(), 1e-14);
  EXPECT_LT((t.block<3, 1>(0, 4) -
             (y.pose.block<3, 1>(0, 4) + dt * y.pose.block<3, 1>(0, 3) + 0.5 * dt * dt * g))
                .norm(),
            1e-13);
  EXPECT_EQ(std::get<lie::GroupValue<lie::EuclideanX>>(prop3.values[1]).element,
            Eigen::VectorXd(y.bias));
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(15, 15);
  a.block<3, 3>(6, 3) = dt * Eigen::Matrix3d::Identity();  // r picks up the velocity error
  EXPECT_LT((prop3.jacobian - a).norm(), 1e-15);
}

// The RMI covariances go through the filter's covariance step, which keeps
// them exactly symmetric (and positive definite) over a long interval.
TEST(PreintegratorTest, RmiCovarianceStaysExactlySymmetric) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  UnicyclePreintegrator unicycle{UnicycleModel(kUnicycleNoise)};
  ImuPreintegrator imu(ImuModel(kImuNoise), TestBias());
  for (int k = 0; k < 500; ++k) {
    unicycle.Integrate(UnicycleModel::Input(0.3 + 0.1 * normal(rng), 1.0 + 0.1 * normal(rng)),
                       0.01);
    ImuModel::Input u;
    for (int i = 0; i < 6; ++i) u(i) = normal(rng);
    u(5) += 9.81;
    imu.Integrate(u, 0.005);
  }
  EXPECT_EQ(unicycle.rmi().covariance, unicycle.rmi().covariance.transpose());
  EXPECT_EQ(imu.rmi().covariance, imu.rmi().covariance.transpose());
  EXPECT_EQ(Eigen::LLT<Eigen::Matrix3d>(unicycle.rmi().covariance).info(), Eigen::Success);
  EXPECT_EQ(Eigen::LLT<ImuModel::Matrix15>(imu.rmi().covariance).info(), Eigen::Success);
}

TEST(PreintegratorTest, RejectsBadInputAndKeepsTheRmi) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  UnicyclePreintegrator unicycle{UnicycleModel(kUnicycleNoise)};
  unicycle.Integrate(UnicycleModel::Input(0.3, 1.0), 0.01);
  const Se2Rmi before2 = unicycle.rmi();
  EXPECT_THROW(unicycle.Integrate(UnicycleModel::Input(nan, 1.0), 0.01), std::invalid_argument);
  try {
    unicycle.Integrate(UnicycleModel::Input(0.3, 1.0), 0.0);
    ADD_FAILURE() << "dt = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dt must be finite and > 0, got 0"));
  }
  EXPECT_EQ(unicycle.rmi().delta, before2.delta);
  EXPECT_EQ(unicycle.rmi().covariance, before2.covariance);
  EXPECT_EQ(unicycle.num_steps(), 1);

  ImuPreintegrator imu(ImuModel(kImuNoise), TestBias());
  imu.Integrate(ImuModel::Input::Constant(0.5), 0.01);
  const ImuRmi before3 = imu.rmi();
  ImuModel::Input bad = ImuModel::Input::Constant(0.5);
  bad(4) = std::numeric_limits<double>::infinity();
  try {
    imu.Integrate(bad, 0.01);
    ADD_FAILURE() << "infinite accel accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ImuPreintegrator::Integrate: input u = [gyro; accel]"));
  }
  EXPECT_THROW(imu.Integrate(ImuModel::Input::Constant(0.5), -0.01), std::invalid_argument);
  EXPECT_EQ(imu.rmi().delta, before3.delta);
  EXPECT_EQ(imu.rmi().covariance, before3.covariance);
  EXPECT_EQ(imu.num_steps(), 1);

  // Finite inputs whose step cannot be applied: u - b overflows, the
  // covariance propagation overflows (a huge rate), or s^2 / dt does (a
  // denormal dt). Each is named, and the RMI is kept bit for bit.
  const ImuModel::Input huge = ImuModel::Input::Constant(1e308);
  ImuPreintegrator opposite(ImuModel(kImuNoise), -huge);
  opposite.Integrate(ImuModel::Input::Zero() - huge + ImuModel::Input::Constant(0.5), 0.01);
  const ImuRmi before_opposite = opposite.rmi();
  try {
    opposite.Integrate(huge, 0.01);
    ADD_FAILURE() << "u - b overflow accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ImuPreintegrator::Integrate: u - bias"));
  }
  EXPECT_EQ(opposite.rmi().covariance, before_opposite.covariance);
  for (const auto& [u, dt] :
       {std::pair<ImuModel::Input, double>{huge, 0.01},
        std::pair<ImuModel::Input, double>{ImuModel::Input::Constant(0.5), 1e-320}}) {
    try {
      imu.Integrate(u, dt);
      ADD_FAILURE() << "a step that overflows was accepted (dt = " << dt << ")";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("ImuPreintegrator::Integrate"));
    }
    EXPECT_EQ(imu.rmi().delta, before3.delta);
    EXPECT_EQ(imu.rmi().covariance, before3.covariance);
    EXPECT_EQ(imu.rmi().bias_jacobian, before3.bias_jacobian);
    EXPECT_EQ(imu.num_steps(), 1);
  }
  EXPECT_THROW(unicycle.Integrate(UnicycleModel::Input(1e308, 1e308), 1e300),
               std::invalid_argument);
  EXPECT_EQ(unicycle.rmi().covariance, before2.covariance);

  EXPECT_THROW(imu.Reset(ImuModel::Bias::Constant(nan), 0.0), std::invalid_argument);
  EXPECT_THROW(unicycle.Reset(nan), std::invalid_argument);
  EXPECT_THROW(UnicyclePreintegrator::Zero(0.0, -1.0, Eigen::Vector3d::Ones()),
               std::invalid_argument);
  EXPECT_THROW(UnicyclePreintegrator::Zero(0.0, 1.0, Eigen::Vector3d(1.0, -1.0, 1.0)),
               std::invalid_argument);
  EXPECT_THROW(ImuPreintegrator::Zero(0.0, nan, ImuPreintegrator::VarianceRate::Ones()),
               std::invalid_argument);
  Se2Rmi broken = unicycle.rmi();
  broken.covariance(1, 1) = nan;
  EXPECT_THROW(ApplyRmi(1, lie::SE2::Identity(), broken), std::invalid_argument);
}

}  // namespace
}  // namespace dclipse::filters
