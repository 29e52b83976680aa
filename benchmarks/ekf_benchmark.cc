// EKF predict and update throughput:
//  - SE2 multi-robot states of 9, 27 and 51 dimensions (3, 9, 17 robots):
//    predict one robot with the unicycle model, and one update with each
//    factor the 2D simulation uses: an inter-robot range (two blocks of the
//    state), a GPS position, and (9 dimensions) the SoTA's pseudomeasurement,
//    a Prior over every block; and one all-pairs ranging epoch (S1's, for
//    9 to 65 robots) range after range and as one joint update;
//  - the 15-dimensional IMU state (SE23 + biases): one IMU predict (the
//    model's A and Q, then the covariance propagation), one update with each
//    factor the 3D simulation uses (a range to an anchor, an altitude, and
//    in a state of two IMU robots an inter-robot range), and a "step" of one
//    predict plus one range update (with the model's propagation returned,
//    or written into one kept across steps);
//  - the workload of navlie's 15-state IMU EKF example (its
//    SimulatedInertialGPSDataset: IMU at 200 Hz, a GPS position at 5 Hz),
//    one IMU predict per step and a position update every 40th step;
//  - one step of IMU preintegration (the RMI a robot shares);
//  - for comparison, the IMU covariance step with Eigen's fixed-size products.
// items_per_second is the number of predicts/updates/steps per second, and
// heap_allocs (benchmarks/heap_allocs.h) the heap allocations per iteration.
// The filter's Predict and Update make none (UpdateJointly's per-factor
// results and its n x n factorizations do); those counted are the models'
// (a Propagation returned by value: BM_Se2Predict, BM_ImuPredict,
// BM_ImuModelPropagate, BM_ImuStep) and the GPS factor BM_ImuGpsWorkload
// builds for each of its updates.
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "benchmarks/heap_allocs.h"
#include "factors/altitude.h"
#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/prior.h"
#include "factors/range_to_anchor.h"
#include "filters/ekf.h"
#include "filters/imu.h"
#include "filters/preintegration.h"
#include "filters/unicycle.h"

namespace dclipse::filters {
namespace {

using benchmarks::RunCountingAllocs;
using lie::SE2;
using lie::SE23;

// The filters gate as the estimators do (EkfOptions' default), unless the
// benchmark's measurements drift away from its state (`gate` false).
EkfOptions Gate(bool gate) {
  EkfOptions options;
  if (!gate) options.default_gate_probability = 1.0;
  return options;
}

// Updates with `factor` once per iteration (the measurement time is the
// filter's), restoring the initial belief every 1000 updates to keep the
// covariance from collapsing. The benchmark fails if an update is gated or
// rejected: its measurements are to be consistent with the state.
void RunUpdates(benchmark::State& state, Ekf& ekf, const factors::Factor& factor) {
  const Eigen::MatrixXd p0 = ekf.covariance();
  const lie::CompositeState x0 = ekf.state();
  RunCountingAllocs(
      state, [&] { ekf.Update(factor, ekf.time()); }, /*period=*/1000,
      [&] { ekf.SetBelief(x0, p0); });
  state.SetItemsProcessed(state.iterations());
  state.counters["state_dim"] = ekf.state().Dim();
  if (!ekf.stats().rejected.empty()) {
    state.SkipWithError((ekf.stats().rejected.begin()->first + " updates").c_str());
  }
}

Ekf MakeSe2Filter(int robots) {
  std::mt19937 rng(1);
  lie::CompositeState x;
  for (int r = 1; r <= robots; ++r) x.Add<SE2>({r, 0}, SE2::Random(rng));
  const int n = x.Dim();
  return Ekf(x, 0.01 * Eigen::MatrixXd::Identity(n, n), 0.0, Gate(true));
}

void BM_Se2Predict(benchmark::State& state) {
  Ekf ekf = MakeSe2Filter(static_cast<int>(state.range(0)));
  const UnicycleModel model({0.01, 0.05, 0.0});
  const Eigen::Vector2d u(0.1, 1.0);
  double t = 0.0;
  RunCountingAllocs(state, [&] {
    t += 0.01;
    ekf.Predict(model.Propagate(ekf.state(), 1, u, 0.01), t);
  });
  state.SetItemsProcessed(state.iterations());
  state.counters["state_dim"] = ekf.state().Dim();
}

void BM_Se2RangeUpdate(benchmark::State& state) {
  Ekf ekf = MakeSe2Filter(static_cast<int>(state.range(0)));
  const auto& x = ekf.state();
  const Eigen::Vector2d l_a(0.2, 0.1), l_b(-0.2, 0.1);
  const SE2::Element& xi = x.Get<SE2>({1, 0});
  const SE2::Element& xj = x.Get<SE2>({2, 0});
  const double range = ((xi.topRightCorner<2, 1>() + xi.topLeftCorner<2, 2>() * l_a) -
                        (xj.topRightCorner<2, 1>() + xj.topLeftCorner<2, 2>() * l_b))
                           .norm();
  RunUpdates(state, ekf, factors::InterRobotRange<SE2>({1, 0}, {2, 0}, range, 0.01, l_a, l_b));
}

void BM_Se2GpsUpdate(benchmark::State& state) {
  Ekf ekf = MakeSe2Filter(static_cast<int>(state.range(0)));
  const Eigen::Vector2d position = ekf.state().Get<SE2>({1, 0}).topRightCorner<2, 1>();
  RunUpdates(state, ekf,
             factors::GlobalPosition<SE2>({1, 0}, position, 0.01 * Eigen::Matrix2d::Identity()));
}

void BM_Se2PriorUpdate(benchmark::State& state) {
  Ekf ekf = MakeSe2Filter(static_cast<int>(state.range(0)));
  RunUpdates(state, ekf, factors::Prior(ekf.state(), ekf.covariance()));
}

// One all-pairs ranging epoch of S1 (four tag pairs per robot pair) on N
// robots' state, applied range after range (Update, the paper's filter) or
// as one UpdateJointly; the belief is restored after each epoch.
// items_per_second counts ranges.
void BM_Se2RangeEpoch(benchmark::State& state) {
  const int robots = static_cast<int>(state.range(0));
  const bool joint = state.range(1) != 0;
  Ekf ekf = MakeSe2Filter(robots);
  const lie::CompositeState x0 = ekf.state();
  const Eigen::MatrixXd p0 = ekf.covariance();
  const std::vector<Eigen::Vector2d> tags = {{0.2, 0.1}, {-0.2, 0.1}};
  std::vector<factors::InterRobotRange<SE2>> ranges;
  for (int i = 1; i <= robots; ++i) {
    for (int j = i + 1; j <= robots; ++j) {
      const SE2::Element& xi = x0.Get<SE2>({i, 0});
      const SE2::Element& xj = x0.Get<SE2>({j, 0});
      for (const Eigen::Vector2d& a : tags) {
        for (const Eigen::Vector2d& b : tags) {
          const double range = ((xi.topRightCorner<2, 1>() + xi.topLeftCorner<2, 2>() * a) -
                                (xj.topRightCorner<2, 1>() + xj.topLeftCorner<2, 2>() * b))
                                   .norm();
          ranges.emplace_back(lie::BlockKey{i, 0}, lie::BlockKey{j, 0}, range, 0.01, a, b);
        }
      }
    }
  }
  std::vector<const factors::Factor*> epoch;
  for (const auto& range : ranges) epoch.push_back(&range);
  RunCountingAllocs(
      state,
      [&] {
        if (joint) {
          ekf.UpdateJointly(epoch, ekf.time());
        } else {
          for (const factors::Factor* range : epoch) ekf.Update(*range, ekf.time());
        }
      },
      /*period=*/1, [&] { ekf.SetBelief(x0, p0); });
  state.SetItemsProcessed(state.iterations() * static_cast<long>(epoch.size()));
  state.counters["state_dim"] = ekf.state().Dim();
  if (!ekf.stats().rejected.empty()) {
    state.SkipWithError((ekf.stats().rejected.begin()->first + " updates").c_str());
  }
}

BENCHMARK(BM_Se2Predict)->Arg(3)->Arg(9)->Arg(17);
BENCHMARK(BM_Se2RangeUpdate)->Arg(3)->Arg(9)->Arg(17);
BENCHMARK(BM_Se2GpsUpdate)->Arg(3)->Arg(9)->Arg(17);
BENCHMARK(BM_Se2PriorUpdate)->Arg(3);
BENCHMARK(BM_Se2RangeEpoch)
    ->ArgsProduct({{9, 17, 33, 65}, {0, 1}})
    ->ArgNames({"robots", "joint"})
    ->Unit(benchmark::kMicrosecond);

// Robots 1, 2, ..: IMU robots (SE23 + biases) 2 m apart on the x axis.
Ekf MakeImuFilter(bool gate, int robots = 1) {
  lie::CompositeState x;
  for (int r = 1; r <= robots; ++r) {
    SE23::Element pose = SE23::Identity();
    pose(0, 4) = 2.0 * (r - 1);
    x.Add<SE23>({r, 0}, pose);
    x.Add<lie::EuclideanX>({r, 1}, Eigen::VectorXd::Zero(6));
  }
  const int n = x.Dim();
  return Ekf(x, 0.01 * Eigen::MatrixXd::Identity(n, n), 0.0, Gate(gate));
}

const ImuModel& Imu() {
  static const ImuModel model({1e-3, 1e-2, 1e-5, 1e-4});
  return model;
}

ImuModel::Input ImuInput() {
  ImuModel::Input u;
  u << 0.1, -0.05, 0.2, 0.3, -0.1, 9.81;
  return u;
}

// A range from robot 1's tag to an anchor, about 5 m away.
factors::RangeToAnchor<SE23> AnchorRange() {
  return factors::RangeToAnchor<SE23>({1, 0}, 5.0, Eigen::Vector3d(3.0, 4.0, 0.1), 0.01,
                                      Eigen::Vector3d(0.1, 0.0, 0.0));
}

void BM_ImuPredict(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const ImuModel::Input u = ImuInput();
  double t = 0.0;
  RunCountingAllocs(state, [&] {
    t += 0.005;
    ekf.Predict(Imu().Propagate(ekf.state(), 1, u, 0.005), t);
  });
  state.SetItemsProcessed(state.iterations());
}

void BM_ImuRangeUpdate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/true);
  RunUpdates(state, ekf, AnchorRange());
}

void BM_ImuAltitudeUpdate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/true);
  RunUpdates(state, ekf, factors::Altitude<SE23>({1, 0}, 0.05, 0.01));
}

// Between two IMU robots (a 30-dimensional state), tags 0.1 m off centre.
void BM_ImuInterRobotRangeUpdate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/true, /*robots=*/2);
  const Eigen::Vector3d lever_arm(0.1, 0.0, 0.0);
  RunUpdates(state, ekf,
             factors::InterRobotRange<SE23>({1, 0}, {2, 0}, 2.0, 0.01, lever_arm, lever_arm));
}

void BM_ImuStep(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const ImuModel::Input u = ImuInput();
  const factors::RangeToAnchor<SE23> factor = AnchorRange();
  double t = 0.0;
  RunCountingAllocs(state, [&] {
    t += 0.005;
    ekf.Predict(Imu().Propagate(ekf.state(), 1, u, 0.005), t);
    ekf.Update(factor, t);
  });
  state.SetItemsProcessed(state.iterations());
}

// BM_ImuStep with one Propagation refilled every step (no allocation after
// the first), as a filter loop would keep it.
void BM_ImuStepReusingPropagation(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const ImuModel::Input u = ImuInput();
  const factors::RangeToAnchor<SE23> factor = AnchorRange();
  Propagation propagation;
  double t = 0.0;
  RunCountingAllocs(state, [&] {
    t += 0.005;
    Imu().Propagate(ekf.state(), 1, u, 0.005, &propagation);
    ekf.Predict(propagation, t);
    ekf.Update(factor, t);
  });
  state.SetItemsProcessed(state.iterations());
}

// The two halves of BM_ImuPredict: the model's propagation (A, Q and the new
// values from the state and input) alone, and the filter's Predict of one
// fixed propagation (validation and covariance propagation).
void BM_ImuModelPropagate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const ImuModel::Input u = ImuInput();
  RunCountingAllocs(state, [&] {
    Propagation propagation = Imu().Propagate(ekf.state(), 1, u, 0.005);
    benchmark::DoNotOptimize(propagation.jacobian.data());
  });
  state.SetItemsProcessed(state.iterations());
}

void BM_ImuPredictGivenPropagation(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const Propagation propagation = Imu().Propagate(ekf.state(), 1, ImuInput(), 0.005);
  double t = 0.0;
  RunCountingAllocs(state, [&] {
    t += 0.005;
    ekf.Predict(propagation, t);
  });
  state.SetItemsProcessed(state.iterations());
}

// navlie's IMU + GPS workload: a step is one IMU sample at 200 Hz, and every
// 40th step (5 Hz) also updates with a GPS position (3D GlobalPosition).
void BM_ImuGpsWorkload(benchmark::State& state) {
  Ekf ekf = MakeImuFilter(/*gate=*/false);
  const ImuModel::Input u = ImuInput();
  Propagation propagation;
  double t = 0.0;
  int step = 0;
  RunCountingAllocs(state, [&] {
    t += 0.005;
    Imu().Propagate(ekf.state(), 1, u, 0.005, &propagation);
    ekf.Predict(propagation, t);
    if (++step == 40) {
      step = 0;
      const Eigen::Vector3d position = ekf.state().Get<SE23>({1, 0}).block<3, 1>(0, 4);
      const factors::GlobalPosition<SE23> gps({1, 0}, position + Eigen::Vector3d(0.01, 0.0, 0.0),
                                              0.01 * Eigen::Matrix3d::Identity());
      ekf.Update(gps, t);
    }
  });
  state.SetItemsProcessed(state.iterations());
}

// One IMU preintegration step (ImuPreintegrator::Integrate), restarted every
// 200 steps (one second) as a robot would start each RMI.
void BM_ImuPreintegrate(benchmark::State& state) {
  ImuPreintegrator preintegrator(Imu());
  const ImuModel::Input u = ImuInput();
  RunCountingAllocs(
      state, [&] { preintegrator.Integrate(u, 0.005); }, /*period=*/200,
      [&] { preintegrator.Reset(ImuModel::Bias::Zero(), 0.0); });
  state.SetItemsProcessed(state.iterations());
}

// For comparison with BM_ImuPredictGivenPropagation: the covariance step
// alone, P <- A P A^T + Q with Eigen's fixed-size 15x15 products (no
// validation, no use of A's identity rows or zero blocks).
void BM_ImuCovarianceFixedSizeEigen(benchmark::State& state) {
  const Propagation propagation =
      Imu().Propagate(MakeImuFilter(/*gate=*/false).state(), 1, ImuInput(), 0.005);
  const ImuModel::Matrix15 a = propagation.jacobian;
  const ImuModel::Matrix15 q = propagation.noise;
  ImuModel::Matrix15 p = 0.01 * ImuModel::Matrix15::Identity();
  RunCountingAllocs(state, [&] {
    p = a * p * a.transpose() + q;
    benchmark::DoNotOptimize(p.data());
  });
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_ImuPredict);
BENCHMARK(BM_ImuModelPropagate);
BENCHMARK(BM_ImuPredictGivenPropagation);
BENCHMARK(BM_ImuCovarianceFixedSizeEigen);
BENCHMARK(BM_ImuRangeUpdate);
BENCHMARK(BM_ImuAltitudeUpdate);
BENCHMARK(BM_ImuInterRobotRangeUpdate);
BENCHMARK(BM_ImuStep);
BENCHMARK(BM_ImuStepReusingPropagation);
BENCHMARK(BM_ImuGpsWorkload);
BENCHMARK(BM_ImuPreintegrate);

}  // namespace
}  // namespace dclipse::filters

BENCHMARK_MAIN();
