#include "consensus/ci.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <Eigen/Cholesky>

#include "lie/matrix_checks.h"

namespace dclipse::consensus {

namespace {

constexpr const char* kAcceptedForms =
    "expected \"trace\", \"logdet\", or a fixed weight in (0, 1), e.g. \"0.5\"";

// Throws unless both are covariances (lie::RequireCovariance) of one size.
void CheckPair(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, const char* where) {
  lie::RequireCovariance(p_i, lie::kAnyNonEmptySize, where, "P_i");
  lie::RequireCovariance(p_j, lie::kAnyNonEmptySize, where, "P_j");
  if (p_i.rows() != p_j.rows()) {
    throw std::invalid_argument(std::string(where) + ": P_i is " + std::to_string(p_i.rows()) +
                                "x" + std::to_string(p_i.rows()) + " but P_j is " +
                                std::to_string(p_j.rows()) + "x" + std::to_string(p_j.rows()));
  }
}

// The CI objective at w for valid inputs: tr P(w), or log det P(w) up to the
// constant log det P_i + log det P_j, i.e. -log det(w P_j + (1 - w) P_i).
// Its evaluations for one pair reuse one workspace: the search below
// evaluates it some 30 times per weight.
class Objective {
 public:
  Objective(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, CiObjective objective)
      : p_i_(p_i), p_j_(p_j), objective_(objective) {}

  double operator()(double w) {
    combination_ = w * p_j_ + (1.0 - w) * p_i_;
    llt_.compute(combination_);
    if (llt_.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    if (objective_ == CiObjective::kLogDet) {
      return -2.0 * llt_.matrixLLT().diagonal().array().log().sum();
    }
    // tr(P_j C^-1 P_i) = sum_ab (P_j)_ab (C^-1 P_i)_ba.
    solved_ = llt_.solve(p_i_);
    return (p_j_.array() * solved_.transpose().array()).sum();
  }

 private:
  const Eigen::MatrixXd& p_i_;
  const Eigen::MatrixXd& p_j_;
  CiObjective objective_;
  Eigen::MatrixXd combination_, solved_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

// Golden section search for the minimizer of a convex objective on [0, 1],
// to an interval of width `tolerance`.
double MinimizeOnUnitInterval(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j,
                              CiObjective objective, double tolerance) {
  Objective f(p_i, p_j, objective);
  const double inverse_phi = 0.5 * (std::sqrt(5.0) - 1.0);  // 0.618...
  double lo = 0.0, hi = 1.0;
  double left = hi - inverse_phi * (hi - lo);
  double right = lo + inverse_phi * (hi - lo);
  double f_left = f(left);
  double f_right = f(right);
  for (int iteration = 0; iteration < 200 && hi - lo > tolerance; ++iteration) {
    if (f_left <= f_right) {
      hi = right;
      right = left;
      f_right = f_left;
      left = hi - inverse_phi * (hi - lo);
      f_left = f(left);
    } else {
      lo = left;
      left = right;
      f_left = f_right;
      right = lo + inverse_phi * (hi - lo);
      f_right = f(right);
    }
  }
  return 0.5 * (lo + hi);
}

// A strict total order on same-sized matrices (lexicographic over the lower
// triangle, column by column): the search always runs on the pair in one
// order, so swapping the robots gives exactly the complementary weight.
// Returns -1, 0 or 1.
int CompareLowerTriangles(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  for (Eigen::Index col = 0; col < a.cols(); ++col) {
    for (Eigen::Index row = col; row < a.rows(); ++row) {
      if (a(row, col) < b(row, col)) return -1;
      if (a(row, col) > b(row, col)) return 1;
    }
  }
  return 0;
}

double Clamp(double w) { return std::clamp(w, kMinCiWeight, 1.0 - kMinCiWeight); }

}  // namespace

Eigen::MatrixXd CiFusedCovariance(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j,
                                  double w) {
  CheckPair(p_i, p_j, "CiFusedCovariance");
  if (!(w >= 0.0 && w <= 1.0)) {
    std::ostringstream message;
    message << "CiFusedCovariance: w must be in [0, 1], got " << w;
    throw std::invalid_argument(message.str());
  }
  // w P_i^-1 + (1 - w) P_j^-1 = P_i^-1 (w P_j + (1 - w) P_i) P_j^-1.
  const Eigen::LLT<Eigen::MatrixXd> llt(w * p_j + (1.0 - w) * p_i);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument(
        "CiFusedCovariance: w P_j + (1 - w) P_i is not numerically positive definite");
  }
  const Eigen::MatrixXd fused = p_j * llt.solve(p_i);
  return 0.5 * (fused + fused.transpose());
}

double CiWeight(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, const CiOptions& options) {
  CheckPair(p_i, p_j, "CiWeight");
  switch (options.objective) {
    case CiObjective::kFixed:
      if (!(options.fixed_weight > 0.0 && options.fixed_weight < 1.0)) {
        std::ostringstream message;
        message << "CiWeight: the fixed weight must be in (0, 1), got " << options.fixed_weight;
        throw std::invalid_argument(message.str());
      }
      return Clamp(options.fixed_weight);
    case CiObjective::kTrace:
    case CiObjective::kLogDet:
      break;
    default:
      throw std::invalid_argument("CiWeight: unknown objective");
  }
  if (!(std::isfinite(options.tolerance) && options.tolerance > 0.0)) {
    std::ostringstream message;
    message << "CiWeight: the tolerance must be finite and > 0, got " << options.tolerance;
    throw std::invalid_argument(message.str());
  }
  const int order = CompareLowerTriangles(p_i, p_j);
  if (order == 0) return 0.5;  // the objective does not depend on w
  if (order < 0)
    return Clamp(MinimizeOnUnitInterval(p_i, p_j, options.objective, options.tolerance));
  return 1.0 - Clamp(MinimizeOnUnitInterval(p_j, p_i, options.objective, options.tolerance));
}

CiOptions ParseCiOptions(const std::string& text) {
  CiOptions options;
  if (text == "trace") {
    options.objective = CiObjective::kTrace;
    return options;
  }
  if (text == "logdet") {
    options.objective = CiObjective::kLogDet;
    return options;
  }
  double weight = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const std::from_chars_result parsed = std::from_chars(begin, end, weight);
  if (text.empty() || parsed.ec != std::errc() || parsed.ptr != end || !(weight > 0.0) ||
      !(weight < 1.0)) {
    throw std::invalid_argument("invalid CI weight \"" + text + "\": " + kAcceptedForms);
  }
  options.objective = CiObjective::kFixed;
  options.fixed_weight = weight;
  return options;
}

std::string ToString(const CiOptions& options) {
  switch (options.objective) {
    case CiObjective::kTrace:
      return "trace";
    case CiObjective::kLogDet:
      return "logdet";
    case CiObjective::kFixed:
      break;
  }
  char buffer[64];
  const std::to_chars_result printed =
      std::to_chars(buffer, buffer + sizeof(buffer), options.fixed_weight);
  return std::string(buffer, printed.ptr);
}

}  // namespace dclipse::consensus
