// Covariance intersection (CI) of two beliefs of the same shared state whose
// cross-correlation is unknown (paper, sec:consensus; ARCHITECTURE.md, step 1).
// Robot i inflates its shared covariance P_i <- P_i / w and its partner's
// P_j <- P_j / (1 - w), which makes the information-form fusion of the two
// consistent whatever their correlation; the fused covariance is
//
//   P(w) = (w P_i^-1 + (1 - w) P_j^-1)^-1 = P_j (w P_j + (1 - w) P_i)^-1 P_i.
//
// The weight w is fixed, or minimizes tr P(w) or log det P(w) over [0, 1]
// (Julier and Uhlmann 1997). Robot j computes the same pair with the roles
// swapped and gets 1 - w, so both robots form the same consensus.
#ifndef DCLIPSE_CONSENSUS_CI_H_
#define DCLIPSE_CONSENSUS_CI_H_

#include <string>

#include <Eigen/Core>

namespace dclipse::consensus {

enum class CiObjective { kFixed, kTrace, kLogDet };

struct CiOptions {
  CiObjective objective = CiObjective::kTrace;
  double fixed_weight = 0.5;  // robot i's w when objective == kFixed
  double tolerance = 1e-8;    // on w, for kTrace and kLogDet
};

// w is kept in [kMinCiWeight, 1 - kMinCiWeight] so that P/w and P/(1-w) stay
// finite.
inline constexpr double kMinCiWeight = 1e-3;

// The fused covariance (w P_i^-1 + (1-w) P_j^-1)^-1 for w in [0, 1], formed
// without inverting P_i or P_j as P_j C^-1 P_i with C = w P_j + (1 - w) P_i
// (one Cholesky factorization of C, a convex combination of SPD matrices);
// the result is exactly symmetric. Throws std::invalid_argument if the sizes
// differ, a matrix is not symmetric positive definite, or w is not in [0, 1].
Eigen::MatrixXd CiFusedCovariance(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, double w);

// Robot i's weight w (robot j uses 1 - w): options.fixed_weight, or the w in
// [0, 1] minimizing tr P(w) or log det P(w) to options.tolerance by golden
// section search (both objectives are convex in w: the matrix inverse is
// operator convex and log det P(w) = log det P_i + log det P_j - log det C
// with log det concave). The result is then clamped to
// [kMinCiWeight, 1 - kMinCiWeight] (a fixed weight too). For the searched
// objectives the pair is taken in a canonical order, so CiWeight(P_j, P_i)
// equals 1 - CiWeight(P_i, P_j) up to the rounding of 1 - w, and two
// identical matrices give 0.5; a fixed weight is the same in both orders,
// so callers that need both robots to agree pass the pair in one agreed
// order (consensus/strategy: the lower robot id first). Throws std::invalid_argument if the sizes
// differ, a matrix is empty or not symmetric positive definite, the fixed weight is not in (0, 1),
// or the tolerance is not finite and > 0.
double CiWeight(const Eigen::MatrixXd& p_i, const Eigen::MatrixXd& p_j, const CiOptions& options);

// Parses a flag value: "trace", "logdet", or a number in (0, 1) (a fixed
// weight; tolerance keeps its default). Throws std::invalid_argument whose
// message quotes the value and lists the accepted forms.
CiOptions ParseCiOptions(const std::string& text);

// The inverse of ParseCiOptions: "trace", "logdet", or the fixed weight in
// the shortest form that parses back to the same double.
std::string ToString(const CiOptions& options);

}  // namespace dclipse::consensus

#endif  // DCLIPSE_CONSENSUS_CI_H_
