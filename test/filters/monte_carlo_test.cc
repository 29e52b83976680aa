// Monte Carlo sanity of the preintegrated covariance: over many noisy input
// sequences (seeded), the errors e = X_q,true (-) X_q,estimate of the RMI
// prediction must be distributed as N(0, Q_pq). Each error is whitened with
// its run's Q_pq (z = L^-1 e, Q_pq = L L^T) and the sample covariance
// S = (1/M) sum z z^T is tested against I with the likelihood-ratio
// statistic M (tr S - ln det S - n), asymptotically chi-square with
// n (n + 1) / 2 degrees of freedom, at the 0.999 quantile; the sample mean
// and the average NEES tr(S) / n are checked at ~4 standard errors.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "filters/preintegration.h"
#include "motion_test_util.h"

namespace dclipse::filters {
namespace {

// Wilson-Hilferty approximation of the chi-square quantile with k degrees of
// freedom at the standard normal quantile z.
double ChiSquareQuantile(double k, double z) {
  const double c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}

constexpr double kNormalQuantile999 = 3.090232;

class WhitenedErrors {
 public:
  explicit WhitenedErrors(int n)
      : n_(n), sum_(Eigen::VectorXd::Zero(n)), outer_(Eigen::MatrixXd::Zero(n, n)) {}

  void Add(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance) {
    const Eigen::LLT<Eigen::MatrixXd> llt(covariance);
    ASSERT_EQ(llt.info(), Eigen::Success);
    const Eigen::VectorXd z = llt.matrixL().solve(error);
    sum_ += z;
    outer_ += z * z.transpose();
    ++count_;
  }

  void ExpectStandardNormal() const {
    const double m = count_;
    const Eigen::VectorXd mean = sum_ / m;
    const Eigen::MatrixXd s = outer_ / m;
    const double nees = s.trace() / n_;
    const double log_det =
        Eigen::LLT<Eigen::MatrixXd>(s).matrixLLT().diagonal().array().log().sum();
    const double statistic = m * (s.trace() - 2.0 * log_det - n_);
    const double threshold = ChiSquareQuantile(n_ * (n_ + 1) / 2.0, kNormalQuantile999);
    EXPECT_LT(statistic, threshold) << "sample covariance of the whitened errors:\n" << s;
    EXPECT_NEAR(nees, 1.0, 4.0 * std::sqrt(2.0 / (n_ * m)));
    EXPECT_LT(mean.cwiseAbs().maxCoeff(), 4.0 / std::sqrt(m)) << mean.transpose();
  }

 private:
  int n_;
  int count_ = 0;
  Eigen::VectorXd sum_;
  Eigen::MatrixXd outer_;
};

TEST(MonteCarloTest, UnicycleRmiCovarianceMatchesSampleCovariance) {
  std::mt19937 rng(51);
  const UnicycleNoise noise{0.5, 0.5, 1.0};
  const UnicycleModel model(noise);
  std::normal_distribution<double> normal;
  const int runs = 4000;
  const int steps = 50;
  const double dt = 0.02;
  const lie::SE2::Element x0 = lie::SE2::Random(rng);
  WhitenedErrors errors(3);
  UnicyclePreintegrator preintegrator(model);
  for (int run = 0; run < runs; ++run) {
    preintegrator.Reset(0.0);
    lie::SE2::Element truth = x0;
    for (int k = 0; k < steps; ++k) {
      const UnicycleModel::Input u_true(1.5 * std::sin(0.1 * k) + 0.5, 2.0);
      // The true twist is the measured one plus the input error w.
      const Eigen::Vector3d w(noise.gyro_std * normal(rng), noise.speed_std * normal(rng),
                              noise.lateral_std * normal(rng));
      const UnicycleModel::Input measured = u_true - w.head<2>();
      truth = truth * lie::SE2::Exp(dt * (UnicycleModel::TwistOf(measured) + w));
      preintegrator.Integrate(measured, dt);
    }
    const Se2Rmi& rmi = preintegrator.rmi();
    errors.Add(lie::SE2::Minus(truth, rmi.Predict(x0)), rmi.covariance);
  }
  errors.ExpectStandardNormal();
}

TEST(MonteCarloTest, ImuRmiCovarianceMatchesSampleCovarianceWithBiasWalk) {
  std::mt19937 rng(52);
  const ImuNoise noise{0.05, 0.2, 0.05, 0.3};
  const ImuModel model(noise);
  std::normal_distribution<double> normal;
  const int runs = 1000;
  const int steps = 100;
  const double dt = 0.01;
  const double input_std[2] = {noise.gyro_density / std::sqrt(dt),
                               noise.accel_density / std::sqrt(dt)};
  const double walk_std[2] = {noise.gyro_bias_walk * std::sqrt(dt),
                              noise.accel_bias_walk * std::sqrt(dt)};
  ImuState x0;
  x0.pose = lie::SE23::Random(rng);
  x0.bias << 0.02, -0.03, 0.01, 0.3, -0.2, 0.1;
  WhitenedErrors errors(15);
  ImuPreintegrator preintegrator(model);
  for (int run = 0; run < runs; ++run) {
    preintegrator.Reset(x0.bias, 0.0);
    lie::SE23::Element truth = x0.pose;
    ImuModel::Bias bias = x0.bias;
    for (int k = 0; k < steps; ++k) {
      ImuModel::Input u_true;
      u_true << 1.2 * std::sin(0.05 * k), 0.8, -0.6 * std::cos(0.04 * k), 1.0 + std::sin(0.1 * k),
          -0.5, 9.9;
      truth = factors::ImuCompose(truth, ImuModel::Increment(u_true, dt), dt, model.gravity());
      ImuModel::Input measured = u_true + bias;
      for (int i = 0; i < 6; ++i) measured(i) += input_std[i / 3] * normal(rng);
      preintegrator.Integrate(measured, dt);
      for (int i = 0; i < 6; ++i) bias(i) += walk_std[i / 3] * normal(rng);
    }
    const ImuRmi& rmi = preintegrator.rmi();
    Eigen::VectorXd e(15);
    e.head<9>() = lie::SE23::Minus(truth, rmi.PredictPose(x0.pose, x0.bias));
    e.tail<6>() = bias - x0.bias;
    errors.Add(e, rmi.covariance);
  }
  errors.ExpectStandardNormal();
}

}  // namespace
}  // namespace dclipse::filters
