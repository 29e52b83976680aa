// Single-robot SE2 (wheel odometry + gyro, GPS, ranges to anchors): the EKF
// is consistent over 100 Monte Carlo trials (average NEES inside the
// two-sided 99% chi-square bounds), the batch estimator recovers the truth
// from noiseless data and beats the EKF's RMSE on noisy data while staying
// consistent, and with 5% gross range errors the gate rejects them and the
// filter stays consistent.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/metrics.h"
#include "factors/global_position.h"
#include "factors/prior.h"
#include "factors/range_to_anchor.h"
#include "factors/relative_motion.h"
#include "filters/batch.h"
#include "filters/chi_square.h"
#include "filters/ekf.h"
#include "filters/preintegration.h"
#include "filters/unicycle.h"

namespace dclipse::filters {
namespace {

using lie::SE2;

constexpr int kTrials = 100;
constexpr double kDt = 0.01;                // odometry at 100 Hz
constexpr int kSteps = 1000;                // 10 s
constexpr int kMeasurementEvery = 10;       // GPS and ranges at 10 Hz
constexpr double kGyroStd = 0.02;           // rad/s per sample
constexpr double kSpeedStd = 0.05;          // m/s per sample
constexpr double kGpsStd = 0.3;             // m
constexpr double kRangeStd = 0.1;           // m
const Eigen::Vector2d kLeverArm(0.2, 0.1);  // tag on the robot, m
const Eigen::Vector3d kInitialStd(0.05, 0.3, 0.3);
const std::vector<Eigen::Vector2d> kAnchors = {{-10, -10}, {10, -10}, {10, 10}, {-10, 10}};

struct Scenario {
  bool noisy = true;
  double outlier_fraction = 0.0;  // of range measurements, +/- 5..10 m
};

// One trial's data: true poses at every step, measured inputs, and the
// measurements at the measurement steps.
struct Trial {
  std::vector<SE2::Element> truth;  // kSteps + 1
  std::vector<Eigen::Vector2d> inputs;
  SE2::Element initial_estimate;
  struct Epoch {
    int step;
    Eigen::Vector2d gps;
    std::vector<double> ranges;    // one per anchor
    std::vector<bool> is_outlier;  // one per anchor
  };
  std::vector<Epoch> epochs;
  int outliers = 0;
};

Trial Simulate(std::mt19937& rng, const Scenario& scenario) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double noise = scenario.noisy ? 1.0 : 0.0;
  Trial trial;
  const double phase = 2.0 * M_PI * uniform(rng);
  trial.truth.push_back(SE2::Make(phase, Eigen::Vector2d(normal(rng), normal(rng))));
  for (int k = 0; k < kSteps; ++k) {
    const double t = k * kDt;
    const Eigen::Vector2d u_true(0.4 * std::sin(0.7 * t + phase), 1.0 + 0.2 * std::sin(0.3 * t));
    trial.truth.push_back(trial.truth.back() * SE2::Exp(kDt * UnicycleModel::TwistOf(u_true)));
    trial.inputs.emplace_back(u_true(0) + noise * kGyroStd * normal(rng),
                              u_true(1) + noise * kSpeedStd * normal(rng));
  }
  const SE2::Tangent x0_error(kInitialStd(0) * normal(rng), kInitialStd(1) * normal(rng),
                              kInitialStd(2) * normal(rng));
  trial.initial_estimate = SE2::Plus(trial.truth.front(), noise * x0_error);
  for (int k = kMeasurementEvery; k <= kSteps; k += kMeasurementEvery) {
    const SE2::Element& x = trial.truth[static_cast<size_t>(k)];
    Trial::Epoch epoch{k, x.topRightCorner<2, 1>(), {}, {}};
    epoch.gps += noise * kGpsStd * Eigen::Vector2d(normal(rng), normal(rng));
    const Eigen::Vector2d tag = x.topRightCorner<2, 1>() + x.topLeftCorner<2, 2>() * kLeverArm;
    for (const Eigen::Vector2d& anchor : kAnchors) {
      double range = (tag - anchor).norm() + noise * kRangeStd * normal(rng);
      const bool outlier = uniform(rng) < scenario.outlier_fraction;
      if (outlier) {
        range += (uniform(rng) < 0.5 ? -1.0 : 1.0) * (5.0 + 5.0 * uniform(rng));
        ++trial.outliers;
      }
      epoch.ranges.push_back(range);
      epoch.is_outlier.push_back(outlier);
    }
    trial.epochs.push_back(epoch);
  }
  return trial;
}

std::vector<std::shared_ptr<const factors::Factor>> MeasurementFactors(const Trial::Epoch& epoch,
                                                                       const lie::BlockKey& key) {
  std::vector<std::shared_ptr<const factors::Factor>> out;
  out.push_back(std::make_shared<factors::GlobalPosition<SE2>>(
      key, epoch.gps, kGpsStd * kGpsStd * Eigen::Matrix2d::Identity()));
  for (size_t a = 0; a < kAnchors.size(); ++a) {
    out.push_back(std::make_shared<factors::RangeToAnchor<SE2>>(key, epoch.ranges[a], kAnchors[a],
                                                                kRangeStd * kRangeStd, kLeverArm));
  }
  return out;
}

UnicycleModel Model() { return UnicycleModel({kGyroStd, kSpeedStd, 0.0}); }
Eigen::Matrix3d InitialCovariance() { return kInitialStd.array().square().matrix().asDiagonal(); }

struct EkfRun {
  double nees = 0.0;                          // over all steps
  std::vector<Eigen::Vector2d> epoch_errors;  // position errors at the epochs
  long gated = 0;
  long outliers_applied = 0;  // outliers the gate let through
};

EkfRun RunEkf(const Trial& trial) {
  const lie::BlockKey key{1, 0};
  lie::CompositeState x0;
  x0.Add<SE2>(key, trial.initial_estimate);
  Ekf ekf(x0, InitialCovariance(), 0.0);
  const UnicycleModel model = Model();
  experiments::NeesAccumulator nees;
  EkfRun run;
  size_t next_epoch = 0;
  for (int k = 1; k <= kSteps; ++k) {
    EXPECT_TRUE(ekf.Predict(model.Propagate(1, ekf.state().Get<SE2>(key), trial.inputs[k - 1], kDt),
                            k * kDt));
    if (next_epoch < trial.epochs.size() && trial.epochs[next_epoch].step == k) {
      const Trial::Epoch& epoch = trial.epochs[next_epoch];
      const auto factors = MeasurementFactors(epoch, key);
      for (size_t f = 0; f < factors.size(); ++f) {
        const UpdateResult result = ekf.Update(*factors[f], k * kDt);
        // factors[0] is the GPS, factors[1 + a] the range to anchor a.
        if (f > 0 && epoch.is_outlier[f - 1] && result.status == UpdateStatus::kApplied) {
          ++run.outliers_applied;
        }
      }
      const SE2::Tangent e = SE2::Minus(trial.truth[k], ekf.state().Get<SE2>(key));
      run.epoch_errors.push_back(e.tail<2>());
      ++next_epoch;
    }
    nees.Add(SE2::Minus(trial.truth[k], ekf.state().Get<SE2>(key)), ekf.covariance());
  }
  run.nees = nees.Nees();
  const auto it = ekf.stats().rejected.find("range_to_anchor/gated");
  run.gated = it == ekf.stats().rejected.end() ? 0 : it->second;
  return run;
}

struct BatchRun {
  double nees = 0.0;
  std::vector<Eigen::Vector2d> epoch_errors;
  double max_error = 0.0;  // over all states, tangent norm
};

// States at step 0 and at every epoch, linked by preintegrated odometry.
BatchRun RunBatch(const Trial& trial) {
  BatchEstimator batch;
  const UnicycleModel model = Model();
  batch.AddVariable({1, 0, 0}, lie::GroupValue<SE2>{trial.initial_estimate});
  batch.AddFactor(std::make_shared<factors::Prior>(
      factors::Prior::OnBlock<SE2>({1, 0, 0}, trial.initial_estimate, InitialCovariance())));
  UnicyclePreintegrator preintegrator(model, 0.0);
  SE2::Element dead_reckoning = trial.initial_estimate;
  int previous = 0;
  for (const Trial::Epoch& epoch : trial.epochs) {
    for (int k = previous; k < epoch.step; ++k) {
      preintegrator.Integrate(trial.inputs[k], kDt);
    }
    dead_reckoning = preintegrator.rmi().Predict(dead_reckoning);
    batch.AddVariable({1, 0, epoch.step}, lie::GroupValue<SE2>{dead_reckoning});
    batch.AddFactor(std::make_shared<factors::RelativeMotion>(
        lie::BlockKey{1, 0, previous}, lie::BlockKey{1, 0, epoch.step}, preintegrator.rmi()));
    for (const auto& factor : MeasurementFactors(epoch, {1, 0, epoch.step})) {
      batch.AddFactor(factor);
    }
    preintegrator.Reset(epoch.step * kDt);
    previous = epoch.step;
  }
  const BatchResult result = batch.Solve();
  EXPECT_TRUE(result.usable) << result.report;
  EXPECT_TRUE(result.covariances_computed);
  BatchRun run;
  experiments::NeesAccumulator nees;
  for (const Trial::Epoch& epoch : trial.epochs) {
    const lie::BlockKey key{1, 0, epoch.step};
    const auto& x = std::get<lie::GroupValue<SE2>>(batch.Value(key)).element;
    const SE2::Tangent e = SE2::Minus(trial.truth[static_cast<size_t>(epoch.step)], x);
    run.epoch_errors.push_back(e.tail<2>());
    run.max_error = std::max(run.max_error, e.norm());
    nees.Add(e, batch.Covariance(key));
  }
  run.nees = nees.Nees();
  return run;
}

double PositionRmse(const std::vector<std::vector<Eigen::Vector2d>>& errors) {
  double sum = 0.0;
  int count = 0;
  for (const auto& trial : errors) {
    for (const Eigen::Vector2d& e : trial) {
      sum += e.squaredNorm() / 2.0;
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

TEST(Se2ConsistencyTest, EkfNeesWithinChiSquareBoundsAndBatchBeatsIt) {
  std::mt19937 rng(20261213);
  std::vector<double> ekf_nees, batch_nees;
  std::vector<std::vector<Eigen::Vector2d>> ekf_errors, batch_errors;
  for (int m = 0; m < kTrials; ++m) {
    const Trial trial = Simulate(rng, {});
    const EkfRun ekf = RunEkf(trial);
    const BatchRun batch = RunBatch(trial);
    ekf_nees.push_back(ekf.nees);
    batch_nees.push_back(batch.nees);
    ekf_errors.push_back(ekf.epoch_errors);
    batch_errors.push_back(batch.epoch_errors);
  }
  const NeesBounds bounds = AverageNeesBounds(kTrials, SE2::kDof);
  const auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s / v.size();
  };
  const double ekf_rmse = PositionRmse(ekf_errors), batch_rmse = PositionRmse(batch_errors);
  std::cout << "SE2 EKF: average NEES " << mean(ekf_nees) << " in [" << bounds.lower << ", "
            << bounds.upper << "], position RMSE at epochs " << ekf_rmse << " m\n"
            << "SE2 batch: average NEES " << mean(batch_nees) << ", position RMSE " << batch_rmse
            << " m\n";
  EXPECT_GT(mean(ekf_nees), bounds.lower);
  EXPECT_LT(mean(ekf_nees), bounds.upper);
  EXPECT_GT(mean(batch_nees), bounds.lower);
  EXPECT_LT(mean(batch_nees), bounds.upper);
  EXPECT_LE(batch_rmse, ekf_rmse);
}

TEST(Se2ConsistencyTest, BatchOnNoiselessDataReturnsTheTruth) {
  std::mt19937 rng(7);
  const Trial trial = Simulate(rng, {/*noisy=*/false});
  const BatchRun batch = RunBatch(trial);
  EXPECT_LT(batch.max_error, 1e-6);
}

TEST(Se2ConsistencyTest, GatingRejectsGrossRangeErrorsAndKeepsConsistency) {
  std::mt19937 rng(99);
  std::vector<double> nees;
  long outliers = 0, gated = 0, outliers_applied = 0;
  for (int m = 0; m < kTrials; ++m) {
    const Trial trial = Simulate(rng, {true, 0.05});
    const EkfRun run = RunEkf(trial);
    nees.push_back(run.nees);
    outliers += trial.outliers;
    gated += run.gated;
    outliers_applied += run.outliers_applied;
  }
  double average = 0.0;
  for (double x : nees) average += x / kTrials;
  const NeesBounds bounds = AverageNeesBounds(kTrials, SE2::kDof);
  std::cout << "SE2 EKF with 5% outliers: " << outliers << " outliers, " << gated
            << " ranges gated, average NEES " << average << " in [" << bounds.lower << ", "
            << bounds.upper << "]\n";
  // Every outlier is >= 5 m (50 sigma) off: all are gated, and at the 0.99
  // gate about 1% of the good ranges too.
  EXPECT_EQ(outliers_applied, 0);
  EXPECT_GE(gated, outliers);
  EXPECT_LT(gated, outliers + 0.03 * kTrials * (kSteps / kMeasurementEvery) * kAnchors.size());
  EXPECT_GT(average, bounds.lower);
  EXPECT_LT(average, bounds.upper);
}

}  // namespace
}  // namespace dclipse::filters
