// Test helpers for the factors: evaluate a Factor at the blocks of a
// lie::CompositeState (whose blocks are the factor's, in order), check its
// tangent Jacobians against tangent-space central differences of the
// residual, r(X_k (+) d), and run ceres::GradientChecker on the whitened
// FactorCostFunction with the lie manifolds.
#ifndef DCLIPSE_TEST_FACTORS_FACTOR_TEST_UTIL_H_
#define DCLIPSE_TEST_FACTORS_FACTOR_TEST_UTIL_H_

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>

#include "factors/ceres_cost.h"
#include "factors/factor.h"
#include "factors/jacobian.h"
#include "lie/ceres_manifold.h"
#include "lie/composite.h"
#include "test/lie/group_test_util.h"

namespace dclipse::factors::testing {

using PoseGroups = ::testing::Types<lie::SE2, lie::SE3, lie::SE23>;
using lie::testing::GroupNames;

struct Evaluation {
  bool ok = false;
  Eigen::VectorXd residual;
  std::vector<Eigen::MatrixXd> jacobians;  // tangent, num_residuals x dof_k
};

// The ambient parameter pointers of a state's blocks.
inline std::vector<const double*> Parameters(const lie::CompositeState& state) {
  std::vector<const double*> parameters;
  for (const auto& block : state.blocks()) parameters.push_back(lie::AmbientData(block.value));
  return parameters;
}

// Fails unless the state's blocks are the factor's blocks (keys, groups and
// sizes, in order).
inline ::testing::AssertionResult LayoutMatches(const Factor& factor,
                                                const lie::CompositeState& state) {
  const auto& specs = factor.blocks();
  if (static_cast<int>(specs.size()) != state.NumBlocks()) {
    return ::testing::AssertionFailure()
           << "factor has " << specs.size() << " blocks, state " << state.NumBlocks();
  }
  for (size_t k = 0; k < specs.size(); ++k) {
    const auto& block = state.blocks()[k];
    if (specs[k].key != block.key || specs[k].kind != lie::KindOf(block.value) ||
        specs[k].dof != block.dim || specs[k].ambient_size != lie::AmbientSize(block.value)) {
      return ::testing::AssertionFailure()
             << "block " << k << " differs: factor " << lie::ToString(specs[k].key) << ", state "
             << lie::ToString(block.key);
    }
  }
  return ::testing::AssertionSuccess();
}

// Evaluates the factor (unwhitened) with or without Jacobians.
inline Evaluation EvaluateAt(const Factor& factor, const lie::CompositeState& state,
                             bool with_jacobians = true) {
  Evaluation out;
  const int m = factor.num_residuals();
  out.residual = Eigen::VectorXd::Constant(m, std::nan(""));
  std::vector<DynamicRowMajorJacobian> buffers;
  std::vector<double*> pointers;
  for (const BlockSpec& spec : factor.blocks()) {
    buffers.emplace_back(DynamicRowMajorJacobian::Constant(m, spec.dof, std::nan("")));
  }
  for (auto& b : buffers) pointers.push_back(b.data());
  const std::vector<const double*> parameters = Parameters(state);
  out.ok = factor.Evaluate(parameters.data(), out.residual.data(),
                           with_jacobians ? pointers.data() : nullptr);
  if (with_jacobians) {
    for (const auto& b : buffers) out.jacobians.emplace_back(b);
  }
  return out;
}

// The residual at state (+) xi, xi the stacked tangent of all blocks.
inline Eigen::VectorXd ResidualAt(const Factor& factor, const lie::CompositeState& state,
                                  const Eigen::VectorXd& xi) {
  const Evaluation e = EvaluateAt(factor, state.Plus(xi), /*with_jacobians=*/false);
  EXPECT_TRUE(e.ok) << "evaluation failed during central differences";
  return e.residual;
}

// d r(X_k (+) d) / d d at 0 by the fourth-order central difference
// (-f(2h) + 8 f(h) - 8 f(-h) + f(-2h)) / 12h, along each tangent direction.
inline Eigen::MatrixXd TangentCentralDifference(const Factor& factor,
                                                const lie::CompositeState& state, int block,
                                                double step) {
  const auto& b = state.blocks()[static_cast<size_t>(block)];
  Eigen::MatrixXd j(factor.num_residuals(), b.dim);
  for (int c = 0; c < b.dim; ++c) {
    Eigen::VectorXd xi = Eigen::VectorXd::Zero(state.Dim());
    auto at = [&](double t) {
      xi(b.offset + c) = t;
      return ResidualAt(factor, state, xi);
    };
    j.col(c) = (-at(2 * step) + 8.0 * at(step) - 8.0 * at(-step) + at(-2 * step)) / (12.0 * step);
  }
  return j;
}

// The analytic tangent Jacobians agree with central differences, relative to
// each block's Jacobian norm (Frobenius).
inline ::testing::AssertionResult TangentJacobiansMatch(const Factor& factor,
                                                        const lie::CompositeState& state,
                                                        double tolerance = 1e-7,
                                                        double step = 1e-5) {
  if (auto layout = LayoutMatches(factor, state); !layout) return layout;
  const Evaluation e = EvaluateAt(factor, state);
  if (!e.ok) return ::testing::AssertionFailure() << "Evaluate returned false";
  for (int k = 0; k < state.NumBlocks(); ++k) {
    const Eigen::MatrixXd numeric = TangentCentralDifference(factor, state, k, step);
    const double error = lie::testing::RelativeError(e.jacobians[static_cast<size_t>(k)], numeric);
    if (!(error < tolerance)) {
      return ::testing::AssertionFailure()
             << factor.type() << " block " << k << ": relative error " << error << "\nanalytic:\n"
             << e.jacobians[static_cast<size_t>(k)] << "\nnumeric:\n"
             << numeric;
    }
  }
  return ::testing::AssertionSuccess();
}

// Ridders' differences in the ambient space start from a step of
// max(1e-5, 1e-5 |x_i|) instead of Ceres' default 1e-2 (at least 0.01 in
// absolute terms): steps of a centimetre are as large as the short ranges
// under test, and off the group they carry SO3::Log across its switch to
// the near-pi formula (cos(theta) = -1/2), where the two formulas agree on
// the group but not off it, which spoils the ambient differences of priors
// with relative angles near 2 pi / 3.
inline ceres::NumericDiffOptions CheckerOptions() {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  return options;
}

// ceres::GradientChecker on FactorCostFunction, each block on its lie
// manifold (lie::MakeManifold). Ceres compares entry by entry, to
// `relative_precision` of the larger of the two entries; an entry that
// happens to be ~1e-3 of its neighbours then carries the rounding of the
// differences (~1e-9 absolute) into a relative error ~1e-6, so the probe
// runs at 1e-6 and the whole tangent Jacobian of each block must also match
// the checker's differences to `norm_tolerance` relative in the Frobenius
// norm.
inline ::testing::AssertionResult GradientCheckerAccepts(
    const std::shared_ptr<const Factor>& factor, const lie::CompositeState& state,
    double relative_precision = 1e-6, double norm_tolerance = 1e-8,
    const ceres::NumericDiffOptions& options = CheckerOptions()) {
  if (auto layout = LayoutMatches(*factor, state); !layout) return layout;
  const FactorCostFunction cost(factor);
  std::vector<std::unique_ptr<ceres::Manifold>> owned;
  std::vector<const ceres::Manifold*> manifolds;
  for (const BlockSpec& spec : factor->blocks()) {
    owned.push_back(lie::MakeManifold(spec.kind, spec.dof));
    manifolds.push_back(owned.back().get());
  }
  const ceres::GradientChecker checker(&cost, &manifolds, options);
  ceres::GradientChecker::ProbeResults results;
  const std::vector<const double*> parameters = Parameters(state);
  if (!checker.Probe(parameters.data(), relative_precision, &results)) {
    return ::testing::AssertionFailure() << factor->type() << ": " << results.error_log;
  }
  double worst_norm_error = 0.0;
  for (size_t k = 0; k < results.local_jacobians.size(); ++k) {
    const Eigen::MatrixXd analytic = results.local_jacobians[k];
    const Eigen::MatrixXd numeric = results.local_numeric_jacobians[k];
    const double error = lie::testing::RelativeError(analytic, numeric);
    worst_norm_error = std::max(worst_norm_error, error);
    if (!(error < norm_tolerance)) {
      return ::testing::AssertionFailure()
             << factor->type() << " block " << k << ": the tangent Jacobian differs from the "
             << "checker's differences by " << error << " relative (Frobenius)\nanalytic:\n"
             << analytic << "\nnumeric:\n"
             << numeric;
    }
  }
  return ::testing::AssertionSuccess()
         << "max entry relative error " << results.maximum_relative_error
         << ", max Frobenius relative error " << worst_norm_error;
}

// Both checks.
inline void ExpectJacobiansCorrect(const std::shared_ptr<const Factor>& factor,
                                   const lie::CompositeState& state) {
  EXPECT_TRUE(TangentJacobiansMatch(*factor, state));
  EXPECT_TRUE(GradientCheckerAccepts(factor, state));
}

// A random symmetric positive-definite n x n covariance, entries ~ scale^2,
// with strong correlations (so the whitened Jacobians are dense).
inline Eigen::MatrixXd RandomCovariance(int n, double scale, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  return scale * scale * (a * a.transpose() / n + 0.2 * Eigen::MatrixXd::Identity(n, n));
}

template <int N>
Eigen::Matrix<double, N, 1> RandomVector(double sigma, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = normal(rng);
  return v;
}

// A random pose whose rotation is far from the identity (angle in
// [1, pi - 0.1]) and whose translations are ~ `spread` metres.
template <class G>
typename G::Element RandomPose(double spread, std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(1.0, M_PI - 0.1);
  typename G::Tangent xi = lie::testing::TangentWithAngle<G>(angle(rng), 1.0, rng);
  typename G::Element x = G::Exp(xi);
  std::normal_distribution<double> normal(0.0, spread);
  const int d = G::kMatrixSize == 3 ? 2 : 3;
  for (int col = d; col < G::kMatrixSize; ++col) {
    for (int row = 0; row < d; ++row) x(row, col) = normal(rng);
  }
  return x;
}

}  // namespace dclipse::factors::testing

#endif  // DCLIPSE_TEST_FACTORS_FACTOR_TEST_UTIL_H_
