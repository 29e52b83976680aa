#include "filters/covariance_propagation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "filters/small_products.h"
#include "lie/matrix_checks.h"

namespace dclipse::filters {
namespace {

using Eigen::Index;
using internal::Accumulate;
using internal::MultiplyTransposed;
using lie::AllFinite;

// What Apply checks of a square process noise q: finite, max |q_ij - q_ji|
// and max |q_ij| (for lie::WithinSymmetryTolerance; both are measured only
// when q is not exactly symmetric), and the least diagonal entry.
struct NoiseSummary {
  bool finite = true;
  double asymmetry = 0.0;
  double scale = 0.0;
  double min_diagonal = std::numeric_limits<double>::infinity();
};

NoiseSummary Summarize(const Eigen::MatrixXd& q) {
  NoiseSummary summary;
  const Index d = q.rows();
  if (d == 0) return summary;
  summary.finite = AllFinite(q);
  if (!summary.finite) return summary;
  summary.min_diagonal = q.diagonal().minCoeff();
  // Every model writes one value per pair (i, j), so an exactly symmetric Q
  // is the rule: look for a differing pair below the diagonal first, and
  // measure the asymmetry only when there is one.
  bool exactly_symmetric = true;
  for (Index j = 0; j < d && exactly_symmetric; ++j) {
    for (Index i = j + 1; i < d; ++i) {
      if (q(i, j) != q(j, i)) {
        exactly_symmetric = false;
        break;
      }
    }
  }
  if (exactly_symmetric) return summary;
  summary.scale = q.cwiseAbs().maxCoeff();
  for (Index j = 0; j < d; ++j) {
    for (Index i = 0; i < d; ++i) {
      summary.asymmetry = std::max(summary.asymmetry, std::abs(q(i, j) - q(j, i)));
    }
  }
  return summary;
}

// The rows of a square `a` that are not the identity's (the tangent entries
// that a propagation does change), in order: row i of |A - I| sums to zero
// exactly when every entry of it is zero, and to NaN or infinity if one is
// not finite, so a non-finite entry always reaches the products (which Apply
// checks). One pass down the columns, which the compiler vectorizes; `sums`
// is scratch.
void FindMovedRows(const Eigen::MatrixXd& a, std::vector<double>* sums, std::vector<int>* moved) {
  const Index d = a.rows();
  sums->assign(d, 0.0);
  // Restrict: the sums do not alias A, so the loops over a column vectorize
  // (with aliasing possible, every += is a store-load round trip).
  double* __restrict sum = sums->data();
  for (Index j = 0; j < d; ++j) {
    const double* __restrict column = a.data() + j * d;
    for (Index i = 0; i < j; ++i) sum[i] += std::abs(column[i]);
    sum[j] += std::abs(column[j] - 1.0);
    for (Index i = j + 1; i < d; ++i) sum[i] += std::abs(column[i]);
  }
  moved->clear();
  for (Index i = 0; i < d; ++i) {
    if (sum[i] != 0.0) moved->push_back(static_cast<int>(i));
  }
}

// Throws unless the indices are distinct and in [0, n).
[[gnu::noinline]] void CheckIndices(const std::vector<int>& indices, Index n) {
  for (size_t k = 0; k < indices.size(); ++k) {
    if (indices[k] < 0 || indices[k] >= n ||
        std::find(indices.begin(), indices.begin() + k, indices[k]) != indices.begin() + k) {
      throw std::invalid_argument("CovariancePropagator: index " + std::to_string(indices[k]) +
                                  " is out of range or repeated");
    }
  }
}

}  // namespace

CovariancePropagator::Result CovariancePropagator::Apply(const Eigen::MatrixXd& a,
                                                         const Eigen::MatrixXd& q,
                                                         const std::vector<int>& indices,
                                                         Eigen::Ref<Eigen::MatrixXd> p) {
  const Index n = p.rows();
  if (p.cols() != n || (n > 0 && p.outerStride() != n)) {
    throw std::invalid_argument(
        "CovariancePropagator: the covariance must be square and contiguous");
  }
  const Index d = static_cast<Index>(indices.size());
  // The callers' indices are one run of consecutive ones (a block, or blocks
  // stored next to each other), which is checked in one pass; others are
  // checked pairwise, out of the hot path.
  bool consecutive = d > 0 && indices.front() >= 0 && indices.front() + d <= n;
  for (Index k = 0; k < d && consecutive; ++k) consecutive = indices[k] == indices.front() + k;
  if (!consecutive) CheckIndices(indices, n);
  if (a.rows() != d || a.cols() != d || q.rows() != d || q.cols() != d) return Result::kMalformed;
  // The products read A and P and write scratch only, so they may run before
  // the checks of A and Q; running them first gives their stores time to
  // land before Write loads them. P changes only after the checks.
  Multiply(a, indices, p.data(), n);
  // The products are finite exactly when A is (a NaN or infinite entry of
  // A's moved rows reaches them whatever P holds, and A's identity rows are
  // finite) and nothing overflowed: checking them rejects both, before P
  // changes.
  const NoiseSummary noise = Summarize(q);
  if (!AllFinite(scratch_.pat) || !AllFinite(scratch_.apat) || !noise.finite) {
    return Result::kNonFinite;
  }
  if (!lie::WithinSymmetryTolerance(noise.asymmetry, noise.scale) || noise.min_diagonal < 0.0) {
    return Result::kBadNoise;
  }
  // P stays exactly symmetric only if what is added to it is.
  if (noise.asymmetry != 0.0) scratch_.q = 0.5 * (q + q.transpose());
  const Eigen::MatrixXd& added = noise.asymmetry == 0.0 ? q : scratch_.q;
  // One run of indices whose moved rows form one run too is written column
  // by column; anything else entry by entry.
  const std::vector<int>& moved = scratch_.moved;
  if (consecutive && (moved.empty() || moved.back() - moved.front() == Index(moved.size()) - 1)) {
    WriteContiguous(added, indices, p.data(), n);
  } else {
    WriteScattered(added, indices, p.data(), n);
  }
  return Result::kApplied;
}

// P <- F P F^T + Q with F = I outside the propagated indices I (in the
// propagation's order). Only the rows M of A that are not the identity's
// change anything: with A_M those rows and J = I_M their state indices,
//   PA = P(:, I) A_M^T                                  (n x m),
//   P'(:, J) = PA,  P'(J, :) = PA^T,  P'(J, J) = A_M PA(I, :),
// and then P'(I, I) += Q. The first product skips A's zero blocks; the
// second is symmetric, computed below its diagonal and mirrored, so P stays
// exactly symmetric for a symmetric Q. Multiply computes the products into
// scratch, WriteContiguous or WriteScattered writes P'.
void CovariancePropagator::Multiply(const Eigen::MatrixXd& a, const std::vector<int>& indices,
                                    const double* p, Index n) {
  Scratch& s = scratch_;
  const int d = static_cast<int>(indices.size());
  FindMovedRows(a, &s.row_sums, &s.moved);
  s.moved_indices.clear();
  for (int i : s.moved) s.moved_indices.push_back(indices[i]);
  const int m = static_cast<int>(s.moved.size());
  s.pat.resize(n, m);
  s.apat.resize(m, m);
  if (m > 0) {
    // A_M(c, k) = a_moved[k * a_moved_ld + c]: A itself when the moved rows
    // are consecutive (a pose block, ahead of its biases), else a copy.
    const double* a_moved = a.data() + s.moved.front();
    Index a_moved_ld = d;
    if (s.moved.back() - s.moved.front() != m - 1) {
      s.a_moved = a(s.moved, Eigen::all);
      a_moved = s.a_moved.data();
      a_moved_ld = m;
    }
    // PA = P(:, I) A_M^T.
    s.x_offsets.resize(d);
    s.w_offsets.resize(d);
    for (int k = 0; k < d; ++k) {
      s.x_offsets[k] = Index{indices[k]} * n;
      s.w_offsets[k] = k * a_moved_ld;
    }
    MultiplyTransposed(p, s.x_offsets.data(), static_cast<int>(n), a_moved, s.w_offsets.data(), 1,
                       m, d,
                       /*skip_zeros=*/true, s.pat.data(), n, Accumulate::kAssign);
    // A_M PA(I, :), three columns at a time from the diagonal down.
    for (int k = 0; k < d; ++k) {
      s.x_offsets[k] = k * a_moved_ld;
      s.w_offsets[k] = indices[k];
    }
    for (int c0 = 0; c0 < m; c0 += 3) {
      MultiplyTransposed(a_moved + c0, s.x_offsets.data(), m - c0, s.pat.data() + Index{c0} * n,
                         s.w_offsets.data(), n, std::min(3, m - c0), d, /*skip_zeros=*/false,
                         s.apat.data() + c0 + Index{c0} * m, m, Accumulate::kAssign);
    }
    s.apat.triangularView<Eigen::StrictlyUpper>() = s.apat.transpose();
  }
}

void CovariancePropagator::WriteContiguous(const Eigen::MatrixXd& q,
                                           const std::vector<int>& indices, double* p, Index n) {
  // I = [o, e) in order and I_M = [mo, me) within it: P' column by column,
  // each changed entry written once.
  //   column in I_M: [0, o) PA; [o, mo) PA + Q; [mo, me) A_M PA(I, :) + Q;
  //                  [me, e) PA + Q; [e, n) PA;
  //   other column in I: [o, mo) P + Q; [mo, me) PA^T + Q; [me, e) P + Q;
  //   column outside I: [mo, me) PA^T.
  // Plain loops: these segments are a few entries long, where Eigen's
  // per-expression setup would cost more than the copies.
  const Scratch& s = scratch_;
  const Index d = static_cast<Index>(indices.size());
  const Index m = static_cast<Index>(s.moved.size());
  const Index o = indices.front();
  const Index e = o + d;
  const Index mo = m > 0 ? indices[s.moved.front()] : o;
  const Index me = mo + m;
  const double* pat = s.pat.data();
  const double* apat = s.apat.data();
  for (Index j = 0; j < n; ++j) {
    double* column = p + j * n;
    if (j >= mo && j < me) {
      const Index c = j - mo;
      const double* pa = pat + c * n;
      const double* qj = q.data() + (j - o) * d;  // qj[i - o] = Q(i - o, j - o)
      for (Index i = 0; i < o; ++i) column[i] = pa[i];
      for (Index i = o; i < mo; ++i) column[i] = pa[i] + qj[i - o];
      for (Index r = 0; r < m; ++r) column[mo + r] = apat[r + c * m] + qj[mo - o + r];
      for (Index i = me; i < e; ++i) column[i] = pa[i] + qj[i - o];
      for (Index i = e; i < n; ++i) column[i] = pa[i];
    } else if (j >= o && j < e) {
      const double* qj = q.data() + (j - o) * d;
      for (Index i = o; i < mo; ++i) column[i] += qj[i - o];
      for (Index r = 0; r < m; ++r) column[mo + r] = pat[j + r * n] + qj[mo - o + r];
      for (Index i = me; i < e; ++i) column[i] += qj[i - o];
    } else {
      for (Index r = 0; r < m; ++r) column[mo + r] = pat[j + r * n];
    }
  }
}

void CovariancePropagator::WriteScattered(const Eigen::MatrixXd& q, const std::vector<int>& indices,
                                          double* p, Index n) {
  // Columns, rows, the block where they cross, then Q.
  const Scratch& s = scratch_;
  const int d = static_cast<int>(indices.size());
  const int m = static_cast<int>(s.moved.size());
  Eigen::Map<Eigen::MatrixXd> pm(p, n, n);
  for (int c = 0; c < m; ++c) pm.col(s.moved_indices[c]) = s.pat.col(c);
  for (int c = 0; c < m; ++c) pm.row(s.moved_indices[c]) = s.pat.col(c).transpose();
  pm(s.moved_indices, s.moved_indices) = s.apat;
  for (int l = 0; l < d; ++l) {
    for (int k = 0; k < d; ++k) pm(indices[k], indices[l]) += q(k, l);
  }
}

}  // namespace dclipse::filters
