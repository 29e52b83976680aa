// EKF predict and update throughput:
//  - SE2 multi-robot states of 9, 27 and 51 dimensions (3, 9, 17 robots):
//    predict one robot with the unicycle model, and one inter-robot range
//    update (two blocks of the state);
//  - the 15-dimensional IMU state (SE23 + biases): one IMU predict (the
//    model's A and Q, then the covariance propagation), one range update, and
//    a "step" of one predict plus one range update (with the model's
//    propagation returned, or written into one kept across steps);
//  - the workload of navlie's 15-state IMU EKF example (its
//    SimulatedInertialGPSDataset: IMU at 200 Hz, a GPS position at 5 Hz),
//    one IMU predict per step and a position update every 40th step;
//  - one step of IMU preintegration (the RMI a robot shares);
//  - for comparison, the IMU covariance step with Eigen's fixed-size products.
// items_per_second is the number of predicts/updates/steps per second.
#include <random>

#include <benchmark/benchmark.h>

#include "factors/global_position.h"
#include "factors/inter_robot_range.h"
#include "factors/range_to_anchor.h"
#include "filters/ekf.h"
#include "filters/imu.h"
#include "filters/preintegration.h"
#include "filters/unicycle.h"

namespace dclipse::filters {
namespace {

using lie::SE2;
using lie::SE23;

Ekf MakeSe2Filter(int robots) {
  std::mt19937 rng(1);
  lie::CompositeState x;
  for (int r = 1; r <= robots; ++r) x.Add<SE2>({r, 0}, SE2::Random(rng));
  const int n = x.Dim();
  EkfOptions options;
  options.default_gate_probability = 1.0;  // measure the update, not the gate
  return Ekf(x, 0.01 * Eigen::MatrixXd::Identity(n, n), 0.0, options);
}

void BM_Se2Predict(benchmark::State& state) {
  Ekf ekf = MakeSe2Filter(static_cast<int>(state.range(0)));
  const UnicycleModel model({0.01, 0.05, 0.0});
  const Eigen::Vector2d u(0.1, 1.0);
  double t = 0.0;
  for (auto _ : state) {
    t += 0.01;
    ekf.Predict(model.Propagate(ekf.state(), 1, u, 0.01), t);
  }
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
  const factors::InterRobotRange<SE2> factor({1, 0}, {2, 0}, range, 0.01, l_a, l_b);
  const Eigen::MatrixXd p0 = ekf.covariance();
  const lie::CompositeState x0 = ekf.state();
  int since_reset = 0;
  for (auto _ : state) {
    ekf.Update(factor, 0.0);
    if (++since_reset == 1000) {  // keep the covariance from collapsing
      state.PauseTiming();
      ekf.SetBelief(x0, p0);
      since_reset = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["state_dim"] = ekf.state().Dim();
}

BENCHMARK(BM_Se2Predict)->Arg(3)->Arg(9)->Arg(17);
BENCHMARK(BM_Se2RangeUpdate)->Arg(3)->Arg(9)->Arg(17);

Ekf MakeImuFilter() {
  lie::CompositeState x;
  x.Add<SE23>({1, 0}, SE23::Identity());
  x.Add<lie::EuclideanX>({1, 1}, Eigen::VectorXd::Zero(6));
  EkfOptions options;
  options.default_gate_probability = 1.0;
  return Ekf(x, 0.01 * Eigen::MatrixXd::Identity(15, 15), 0.0, options);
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

void BM_ImuPredict(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const ImuModel::Input u = ImuInput();
  double t = 0.0;
  for (auto _ : state) {
    t += 0.005;
    ekf.Predict(Imu().Propagate(ekf.state(), 1, u, 0.005), t);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ImuRangeUpdate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const factors::RangeToAnchor<SE23> factor({1, 0}, 5.0, Eigen::Vector3d(3.0, 4.0, 0.1), 0.01,
                                            Eigen::Vector3d(0.1, 0.0, 0.0));
  const Eigen::MatrixXd p0 = ekf.covariance();
  const lie::CompositeState x0 = ekf.state();
  int since_reset = 0;
  for (auto _ : state) {
    ekf.Update(factor, 0.0);
    if (++since_reset == 1000) {
      state.PauseTiming();
      ekf.SetBelief(x0, p0);
      since_reset = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ImuStep(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const ImuModel::Input u = ImuInput();
  const factors::RangeToAnchor<SE23> factor({1, 0}, 5.0, Eigen::Vector3d(3.0, 4.0, 0.1), 0.01,
                                            Eigen::Vector3d(0.1, 0.0, 0.0));
  double t = 0.0;
  for (auto _ : state) {
    t += 0.005;
    ekf.Predict(Imu().Propagate(ekf.state(), 1, u, 0.005), t);
    ekf.Update(factor, t);
  }
  state.SetItemsProcessed(state.iterations());
}

// BM_ImuStep with one Propagation refilled every step (no allocation after
// the first), as a filter loop would keep it.
void BM_ImuStepReusingPropagation(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const ImuModel::Input u = ImuInput();
  const factors::RangeToAnchor<SE23> factor({1, 0}, 5.0, Eigen::Vector3d(3.0, 4.0, 0.1), 0.01,
                                            Eigen::Vector3d(0.1, 0.0, 0.0));
  Propagation propagation;
  double t = 0.0;
  for (auto _ : state) {
    t += 0.005;
    Imu().Propagate(ekf.state(), 1, u, 0.005, &propagation);
    ekf.Predict(propagation, t);
    ekf.Update(factor, t);
  }
  state.SetItemsProcessed(state.iterations());
}

// The two halves of BM_ImuPredict: the model's propagation (A, Q and the new
// values from the state and input) alone, and the filter's Predict of one
// fixed propagation (validation and covariance propagation).
void BM_ImuModelPropagate(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const ImuModel::Input u = ImuInput();
  for (auto _ : state) {
    Propagation propagation = Imu().Propagate(ekf.state(), 1, u, 0.005);
    benchmark::DoNotOptimize(propagation.jacobian.data());
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ImuPredictGivenPropagation(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const Propagation propagation = Imu().Propagate(ekf.state(), 1, ImuInput(), 0.005);
  double t = 0.0;
  for (auto _ : state) {
    t += 0.005;
    ekf.Predict(propagation, t);
  }
  state.SetItemsProcessed(state.iterations());
}

// navlie's IMU + GPS workload: a step is one IMU sample at 200 Hz, and every
// 40th step (5 Hz) also updates with a GPS position (3D GlobalPosition).
void BM_ImuGpsWorkload(benchmark::State& state) {
  Ekf ekf = MakeImuFilter();
  const ImuModel::Input u = ImuInput();
  Propagation propagation;
  double t = 0.0;
  int step = 0;
  for (auto _ : state) {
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
  }
  state.SetItemsProcessed(state.iterations());
}

// One IMU preintegration step (ImuPreintegrator::Integrate), restarted every
// 200 steps (one second) as a robot would start each RMI.
void BM_ImuPreintegrate(benchmark::State& state) {
  ImuPreintegrator preintegrator(Imu());
  const ImuModel::Input u = ImuInput();
  int steps = 0;
  for (auto _ : state) {
    preintegrator.Integrate(u, 0.005);
    if (++steps == 200) {
      state.PauseTiming();
      preintegrator.Reset(ImuModel::Bias::Zero(), 0.0);
      steps = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

// For comparison with BM_ImuPredictGivenPropagation: the covariance step
// alone, P <- A P A^T + Q with Eigen's fixed-size 15x15 products (no
// validation, no use of A's identity rows or zero blocks).
void BM_ImuCovarianceFixedSizeEigen(benchmark::State& state) {
  const Propagation propagation = Imu().Propagate(MakeImuFilter().state(), 1, ImuInput(), 0.005);
  const ImuModel::Matrix15 a = propagation.jacobian;
  const ImuModel::Matrix15 q = propagation.noise;
  ImuModel::Matrix15 p = 0.01 * ImuModel::Matrix15::Identity();
  for (auto _ : state) {
    p = a * p * a.transpose() + q;
    benchmark::DoNotOptimize(p.data());
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_ImuPredict);
BENCHMARK(BM_ImuModelPropagate);
BENCHMARK(BM_ImuPredictGivenPropagation);
BENCHMARK(BM_ImuCovarianceFixedSizeEigen);
BENCHMARK(BM_ImuRangeUpdate);
BENCHMARK(BM_ImuStep);
BENCHMARK(BM_ImuStepReusingPropagation);
BENCHMARK(BM_ImuGpsWorkload);
BENCHMARK(BM_ImuPreintegrate);

}  // namespace
}  // namespace dclipse::filters

BENCHMARK_MAIN();
