// Single-robot SE23 IMU with gyro/accel biases, ranges to anchors and an
// altimeter: the EKF's average NEES over 100 Monte Carlo trials is inside
// the two-sided 99% chi-square bounds, for the 15-dimensional state
// (extended pose and biases) and for the position alone.
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/metrics.h"
#include "factors/altitude.h"
#include "factors/range_to_anchor.h"
#include "filters/chi_square.h"
#include "filters/ekf.h"
#include "filters/imu.h"

namespace dclipse::filters {
namespace {

using lie::SE23;

constexpr int kTrials = 100;
constexpr double kDt = 0.01;            // IMU at 100 Hz
constexpr int kSteps = 1000;            // 10 s
constexpr int kMeasurementEvery = 10;   // ranges and altimeter at 10 Hz
constexpr double kRangeStd = 0.1;       // m
constexpr double kAltimeterStd = 0.05;  // m
const Eigen::Vector3d kLeverArm(0.1, -0.05, 0.02);
const std::vector<Eigen::Vector3d> kAnchors = {{-5, -5, 0}, {5, -5, 3}, {5, 5, 0},
                                               {-5, 5, 3},  {0, 6, 1},  {0, -6, 2}};

ImuNoise Noise() { return {1e-3, 1e-2, 1e-5, 1e-4}; }

Eigen::Matrix<double, 15, 1> InitialStd() {
  Eigen::Matrix<double, 15, 1> s;
  s << 0.02, 0.02, 0.02, 0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.005, 0.005, 0.005, 0.05, 0.05, 0.05;
  return s;
}

lie::CompositeState ToComposite(const ImuState& x) {
  lie::CompositeState state;
  state.Add<SE23>({1, 0}, x.pose);
  state.Add<lie::EuclideanX>({1, 1}, x.bias);
  return state;
}

struct TrialResult {
  double nees_full = 0.0;
  double nees_position = 0.0;
};

TrialResult RunTrial(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 2.0 * M_PI);
  const ImuModel model(Noise());
  const Eigen::Matrix<double, 15, 1> initial_std = InitialStd();

  ImuState truth;
  truth.pose = SE23::Identity();
  truth.pose.topLeftCorner<3, 3>() = lie::SO3::Exp(Eigen::Vector3d(0, 0, uniform(rng)));
  truth.pose.col(4).head<3>() = Eigen::Vector3d(0.0, 0.0, 1.0);
  for (int i = 0; i < 6; ++i) truth.bias(i) = initial_std(9 + i) * normal(rng);

  Eigen::VectorXd x0_error(15);
  for (int i = 0; i < 15; ++i) x0_error(i) = initial_std(i) * normal(rng);
  const lie::CompositeState estimate0 = ToComposite(truth).Plus(x0_error);
  Ekf ekf(estimate0, Eigen::MatrixXd(initial_std.array().square().matrix().asDiagonal()), 0.0);

  const Eigen::Matrix<double, 12, 1> noise_std = model.DiscreteNoise(kDt).diagonal().cwiseSqrt();
  experiments::NeesAccumulator full, position;
  const double phase = uniform(rng);
  for (int k = 1; k <= kSteps; ++k) {
    const double t = (k - 1) * kDt;
    // Nominal body rate and specific force (hovering against gravity with
    // gentle accelerations), measured with the true bias.
    const Eigen::Matrix3d c = truth.pose.topLeftCorner<3, 3>();
    Eigen::Matrix<double, 6, 1> nominal;
    nominal.head<3>() << 0.1 * std::sin(0.5 * t + phase), 0.1 * std::cos(0.3 * t),
        0.3 * std::sin(0.2 * t);
    nominal.tail<3>() = c.transpose() * (-model.gravity()) +
                        Eigen::Vector3d(0.3 * std::sin(0.4 * t), 0.3 * std::cos(0.5 * t + phase),
                                        0.1 * std::sin(0.3 * t));
    const ImuModel::Input measured = nominal + truth.bias;
    ImuModel::Noise w;
    for (int i = 0; i < 12; ++i) w(i) = noise_std(i) * normal(rng);
    truth = model.Predict(truth, measured, kDt, w);

    EXPECT_TRUE(ekf.Predict(model.Propagate(ekf.state(), 1, measured, kDt), k * kDt));
    if (k % kMeasurementEvery == 0) {
      const Eigen::Vector3d r = truth.pose.col(4).head<3>();
      const Eigen::Vector3d tag = r + truth.pose.topLeftCorner<3, 3>() * kLeverArm;
      for (const Eigen::Vector3d& anchor : kAnchors) {
        const factors::RangeToAnchor<SE23> range({1, 0},
                                                 (tag - anchor).norm() + kRangeStd * normal(rng),
                                                 anchor, kRangeStd * kRangeStd, kLeverArm);
        ekf.Update(range, k * kDt);
      }
      const factors::Altitude<SE23> altitude({1, 0}, r.z() + kAltimeterStd * normal(rng),
                                             kAltimeterStd * kAltimeterStd);
      ekf.Update(altitude, k * kDt);
    }
    const Eigen::VectorXd e = ToComposite(truth).Minus(ekf.state());
    full.Add(e, ekf.covariance());
    position.Add(e.segment<3>(6), ekf.covariance().block<3, 3>(6, 6));
  }
  return {full.Nees(), position.Nees()};
}

TEST(ImuConsistencyTest, EkfNeesWithinChiSquareBounds) {
  std::mt19937 rng(4242);
  double full = 0.0, position = 0.0;
  for (int m = 0; m < kTrials; ++m) {
    const TrialResult r = RunTrial(rng);
    full += r.nees_full / kTrials;
    position += r.nees_position / kTrials;
  }
  const NeesBounds full_bounds = AverageNeesBounds(kTrials, 15);
  const NeesBounds position_bounds = AverageNeesBounds(kTrials, 3);
  std::cout << "IMU EKF: average NEES (15 states) " << full << " in [" << full_bounds.lower << ", "
            << full_bounds.upper << "]; position " << position << " in [" << position_bounds.lower
            << ", " << position_bounds.upper << "]\n";
  EXPECT_GT(full, full_bounds.lower);
  EXPECT_LT(full, full_bounds.upper);
  EXPECT_GT(position, position_bounds.lower);
  EXPECT_LT(position, position_bounds.upper);
}

}  // namespace
}  // namespace dclipse::filters
