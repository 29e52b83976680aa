// The centralized baselines on any trial (observer 0, every target):
//
// - CentralizedEkf: one filters::Ekf over all robots' states with every
//   measurement once (an inter-robot range heard by both robots too),
//   propagated with every robot's own inputs (the trial's robot model).
// - CentralizedBatch: the MAP estimate of all trajectories at once
//   (filters::BatchEstimator): one variable per robot block per key frame
//   of that robot (t = 0, every evaluation time and the time of every
//   measurement that involves it), its inputs preintegrated between its key
//   frames into the robot model's RMI factors (RobotModel::RmiFactors: the
//   planar RelativeMotion; the IMU's bias-corrected ImuRelativeMotion and
//   the bias random walk), the same measurement factors as the EKF, placed
//   at their key frames, and the EKF's outlier gate; anchored by the shared
//   initial belief as a prior on each robot's first state, initialized at
//   the estimates of a centralized EKF (its joint update, which is cheaper
//   at the sizes of S1) that fuses each robot pair's inter-robot
//   measurements at one instant per initializer period only
//   (internal::InitializerThinning), reporting the marginal covariances of
//   the poses at the evaluation times and the gated measurements per type.
//   The initializer only moves the start: the batch's factors hold every
//   measurement.
#ifndef DCLIPSE_EXPERIMENTS_CENTRALIZED_H_
#define DCLIPSE_EXPERIMENTS_CENTRALIZED_H_

#include <limits>
#include <string>
#include <vector>

#include "experiments/estimator.h"
#include "factors/factor.h"
#include "filters/batch.h"
#include "filters/ekf.h"

namespace dclipse::experiments {

// How the centralized EKF applies the measurements of one instant: one
// Ekf::Update after another (the paper's filter, and the default), or as
// one Ekf::UpdateJointly (O(n^3) per instant instead of O(m n^2): for teams
// far larger than the paper's, where an all-pairs ranging epoch holds many
// more ranges than the state has dimensions).
enum class CentralizedUpdate { kSequential, kJoint };
std::string ToString(CentralizedUpdate update);
// Throws std::invalid_argument naming the known ones.
CentralizedUpdate ParseCentralizedUpdate(const std::string& name);

class CentralizedEkf final : public Estimator {
 public:
  explicit CentralizedEkf(filters::EkfOptions options = {},
                          CentralizedUpdate update = CentralizedUpdate::kSequential)
      : options_(std::move(options)), update_(update) {}
  std::string name() const override { return "centralized"; }
  std::string kind() const override { return "centralized"; }
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

 private:
  filters::EkfOptions options_;
  CentralizedUpdate update_;
};

class CentralizedBatch final : public Estimator {
 public:
  // The default gate drops gross outliers only (p = 0.9999, 3.9 sigma for a
  // range): it tests residuals at the batch's own first solution, where
  // dropping the EKF's 1% tail (p = 0.99) of good measurements removes the
  // information that corrects the largest errors (on S1 the batch's
  // position aRMSE grew by 20%).
  //
  // The initializer's period p = initializer_period_s (0: every instant;
  // internal::InitializerThinning): its EKF fuses a robot pair's
  // inter-robot measurements at one instant per p, every single-robot
  // measurement (GPS, anchors, altimeter) always. README.md ("The batch's
  // initializer") has what it saves and how far the solution moves.
  // Throws std::invalid_argument for a negative or non-finite period.
  static constexpr double kInitializerPeriodS = 0.1;
  explicit CentralizedBatch(filters::BatchOptions options = Gated(0.9999),
                            double initializer_period_s = kInitializerPeriodS);
  static filters::BatchOptions Gated(double gate_probability) {
    filters::BatchOptions options;
    options.gate_probability = gate_probability;
    return options;
  }
  std::string name() const override { return "batch"; }
  std::string kind() const override { return "batch"; }
  // Throws std::runtime_error if the solver does not return a usable
  // solution with covariances.
  EstimatorOutput Run(const Trial& trial, const std::vector<double>& eval_times) const override;

  // About how much memory Run needs for the trial at its peak: its problem
  // holds every measurement of the trial (its key-frame factor, the factor
  // graph's term, the normal equations' share and the sparse factor's),
  // kBytesPerMeasurement each. Measured as the peak resident size of the
  // process for one 30 s S1 trial over its measurements: 0.90 KiB with 9
  // robots (216,000 ranges), 0.77 KiB with 17, 0.67 KiB with 33 (3.2
  // million; 2.1 GiB).
  static constexpr double kBytesPerMeasurement = 1024.0;
  static long CountMeasurements(const Trial& trial);
  static double MemoryEstimateBytes(const Trial& trial) {
    return kBytesPerMeasurement * static_cast<double>(CountMeasurements(trial));
  }

 private:
  filters::BatchOptions options_;
  double initializer_period_s_;
};

namespace internal {

// Which measurements CentralizedBatch's initializer fuses. A measurement
// whose blocks name two robots belongs to the stream of its type and robot
// pair (either order), and is fused at the stream's first instant in each
// period [k p, (k + 1) p), p = period_s (times within
// consensus::kSameInstant of k p count in period k), with every
// measurement of the stream at that same instant; the others are skipped.
// Periods on one grid rather than p after each stream's last: streams whose
// rates p divides then meet at the same instants (S1's ranges and GPS at
// 10 Hz), one joint update for them all; spaced from each last, S1's
// ranges went in 0.02 s after its GPS, and the batch took 5% more time
// (N = 17, 4 trials on one thread: 6.03 against 5.76 s). A measurement of
// one robot (or of more than two, or of a robot outside 1..num_robots,
// which the EKF then refuses as ever) is always fused, as is every one
// with a period of at most kSameInstant. Streams by robot pair, not by
// type alone: a type whose robots take turns (a TDMA schedule, staggered
// altimeters) would otherwise alias with the period and starve some robots
// of every measurement. Expects the events' time order
// (Trial::ForEachEvent); one in or before its stream's last fused period
// is skipped.
class InitializerThinning {
 public:
  // Throws std::invalid_argument for a negative or non-finite period.
  InitializerThinning(int num_robots, double period_s);
  static void RequireValidPeriod(double period_s);

  bool Fuses(const factors::Factor& factor, double t);

 private:
  struct Fused {                                               // a stream's last fused instant
    double window = -std::numeric_limits<double>::infinity();  // its period's k
    double time = -std::numeric_limits<double>::infinity();
  };
  struct Streams {  // of one measurement type
    std::string type;
    std::vector<Fused> last_fused;  // per robot pair (i, j), i < j: (i - 1) N + j - 1
  };
  int num_robots_;
  double period_s_;
  std::vector<Streams> streams_;
};

}  // namespace internal
}  // namespace dclipse::experiments

#endif  // DCLIPSE_EXPERIMENTS_CENTRALIZED_H_
