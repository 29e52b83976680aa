#include "experiments/metrics.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace dclipse::experiments {

const PoseComponents& ComponentsOf(lie::GroupKind kind) {
  static const PoseComponents kSe2{
      "SE2", {0, 1}, {0, 0}, {1, 2}, {"heading", "x", "y"}, {"rad", "m", "m"}};
  static const PoseComponents kSe3{"SE3",
                                   {0, 3},
                                   {0, 0},
                                   {3, 3},
                                   {"phi_x", "phi_y", "phi_z", "x", "y", "z"},
                                   {"rad", "rad", "rad", "m", "m", "m"}};
  static const PoseComponents kSe23{"SE23",
                                    {0, 3},
                                    {3, 3},
                                    {6, 3},
                                    {"phi_x", "phi_y", "phi_z", "v_x", "v_y", "v_z", "x", "y", "z"},
                                    {"rad", "rad", "rad", "mps", "mps", "mps", "m", "m", "m"}};
  switch (kind) {
    case lie::GroupKind::kSE2:
      return kSe2;
    case lie::GroupKind::kSE3:
      return kSe3;
    case lie::GroupKind::kSE23:
      return kSe23;
    default:
      throw std::invalid_argument("ComponentsOf: group " + std::to_string(static_cast<int>(kind)) +
                                  " is not a pose");
  }
}

namespace {

// use(e) for e = x (-) y in the group's own (fixed-size) tangent.
// `names` say what x and y are, for the error of two different groups.
template <class Use>
auto WithPoseError(const lie::BlockValue& x, const lie::BlockValue& y, const char* names,
                   const Use& use) {
  if (x.index() != y.index()) {
    throw std::invalid_argument(std::string(names) + ": " + lie::GroupName(x) + " and " +
                                lie::GroupName(y));
  }
  return std::visit(
      [&](const auto& a) {
        using Value = std::decay_t<decltype(a)>;
        return use(Value::Group::Minus(a.element, std::get<Value>(y).element));
      },
      x);
}

// Up to a pose's size (SE_2(3): 9), the Cholesky factor and the solve go in
// stack storage, used through the dynamic-size views that a heap copy's
// operations take: the same kernels, so the same bits (metrics_test checks
// them), without a heap allocation; the study takes NEES per estimate and
// evaluation time. A fixed-size Matrix3d would not do: its triangular solve
// sums in another order.
constexpr Eigen::Index kMaxPoseDof = 9;
struct PoseScratch {
  double vector[kMaxPoseDof];
  double matrix[kMaxPoseDof * kMaxPoseDof];
};

// e^T sigma^-1 e with sigma factored in place (Eigen's in-place LLT).
double MahalanobisSquaredInPlace(const Eigen::VectorXd& e, Eigen::Ref<Eigen::MatrixXd> sigma) {
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(sigma);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("MahalanobisSquared: covariance is not positive definite");
  }
  if (e.size() > kMaxPoseDof) return llt.matrixL().solve(e).squaredNorm();
  PoseScratch scratch;
  Eigen::Map<Eigen::VectorXd> x(scratch.vector, e.size());
  x = e;
  llt.matrixL().solveInPlace(x);
  return x.squaredNorm();
}

}  // namespace

Eigen::VectorXd PoseError(const lie::BlockValue& truth, const lie::BlockValue& estimate) {
  return WithPoseError(truth, estimate, "PoseError of truth and estimate",
                       [](const auto& e) -> Eigen::VectorXd { return e; });
}

double PoseDistance(const lie::BlockValue& x, const lie::BlockValue& y) {
  // Through a dynamic-size view: a fixed-size vector's norm may sum in
  // another order than PoseError's VectorXd.
  return WithPoseError(x, y, "PoseDistance of x and y", [](const auto& e) {
    return Eigen::Map<const Eigen::VectorXd>(e.data(), e.size()).norm();
  });
}

double MahalanobisSquared(const Eigen::VectorXd& e, const Eigen::MatrixXd& sigma) {
  if (sigma.rows() != e.size() || sigma.cols() != e.size()) {
    throw std::invalid_argument("MahalanobisSquared: error of size " + std::to_string(e.size()) +
                                " with a " + std::to_string(sigma.rows()) + "x" +
                                std::to_string(sigma.cols()) + " covariance");
  }
  if (e.size() > kMaxPoseDof) {
    Eigen::MatrixXd copy = sigma;
    return MahalanobisSquaredInPlace(e, copy);
  }
  PoseScratch scratch;
  Eigen::Map<Eigen::MatrixXd> copy(scratch.matrix, sigma.rows(), sigma.cols());
  copy = sigma;
  return MahalanobisSquaredInPlace(e, copy);
}

namespace {

// A planar pose's 3 x 3 covariances go in fixed size (no allocations: the
// study evaluates W2 per estimate and evaluation time).
bool IsThreeByThree(const Eigen::MatrixXd& a) { return a.rows() == 3 && a.cols() == 3; }

template <class Matrix>
Matrix SqrtPsdOf(const Matrix& a) {
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(0.5 * (a + a.transpose()));
  const auto roots = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().eval();
  return eig.eigenvectors() * roots.asDiagonal() * eig.eigenvectors().transpose();
}

// tr((Sy^1/2 Sx Sy^1/2)^1/2) is the sum of the roots of that matrix's
// eigenvalues: its eigenvectors are not needed.
template <class Matrix>
double BuresOf(const Matrix& sigma_x, const Matrix& sigma_y, const Matrix& root_y) {
  const Matrix cross = root_y * sigma_x * root_y;
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(0.5 * (cross + cross.transpose()),
                                                  Eigen::EigenvaluesOnly);
  const double root_trace = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
  const double squared = sigma_x.trace() + sigma_y.trace() - 2.0 * root_trace;
  return std::sqrt(std::max(0.0, squared));
}

}  // namespace

Eigen::MatrixXd SqrtPsd(const Eigen::MatrixXd& a) {
  if (IsThreeByThree(a)) return SqrtPsdOf<Eigen::Matrix3d>(a);
  return SqrtPsdOf(a);
}

double Bures(const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y) {
  return Bures(sigma_x, sigma_y, SqrtPsd(sigma_y));
}

double Bures(const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y,
             const Eigen::MatrixXd& root_y) {
  if (IsThreeByThree(sigma_x) && IsThreeByThree(sigma_y) && IsThreeByThree(root_y)) {
    return BuresOf<Eigen::Matrix3d>(sigma_x, sigma_y, root_y);
  }
  return BuresOf<Eigen::MatrixXd>(sigma_x, sigma_y, root_y);
}

double Wasserstein2Parts::Total() const { return std::hypot(mean, covariance); }

Wasserstein2Parts Wasserstein2(const lie::BlockValue& mu_x, const lie::BlockValue& mu_y,
                               const Eigen::MatrixXd& sigma_x, const Eigen::MatrixXd& sigma_y,
                               const Eigen::MatrixXd& root_y) {
  return {PoseDistance(mu_x, mu_y), Bures(sigma_x, sigma_y, root_y)};
}

void ArmseAccumulator::Add(int step, Eigen::Ref<const Eigen::VectorXd> error) {
  if (step < 0 || step >= num_steps()) {
    throw std::out_of_range("ArmseAccumulator: step " + std::to_string(step) + " of " +
                            std::to_string(num_steps()));
  }
  sum_[static_cast<size_t>(step)] += error.squaredNorm() / static_cast<double>(error.size());
  ++count_[static_cast<size_t>(step)];
}

double ArmseAccumulator::Armse(int step) const {
  const size_t k = static_cast<size_t>(step);
  if (count_[k] == 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(sum_[k] / count_[k]);
}

std::vector<double> ArmseAccumulator::Series() const {
  std::vector<double> series(sum_.size());
  for (int k = 0; k < num_steps(); ++k) series[static_cast<size_t>(k)] = Armse(k);
  return series;
}

double ArmseAccumulator::TimeAverage() const {
  double total = 0.0;
  int n = 0;
  for (int k = 0; k < num_steps(); ++k) {
    if (count_[static_cast<size_t>(k)] == 0) continue;
    total += Armse(k);
    ++n;
  }
  return n == 0 ? std::numeric_limits<double>::quiet_NaN() : total / n;
}

double NeesAccumulator::Add(const Eigen::VectorXd& error, const Eigen::MatrixXd& covariance) {
  if (steps_ > 0 && error.size() != dim_) {
    throw std::invalid_argument("NeesAccumulator: error dimension changed");
  }
  dim_ = static_cast<int>(error.size());
  const double squared = MahalanobisSquared(error, covariance);
  sum_ += squared;
  ++steps_;
  return squared;
}

double NeesAccumulator::Nees() const {
  if (steps_ == 0) return std::numeric_limits<double>::quiet_NaN();
  return sum_ / (static_cast<double>(steps_) * dim_);
}

}  // namespace dclipse::experiments
