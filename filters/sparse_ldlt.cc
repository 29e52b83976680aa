#include "filters/sparse_ldlt.h"

#include <algorithm>

namespace dclipse::filters {
namespace {

// y_r -= sum_c L_r,(i+c) y_(i+c), c = 0, ..., W-1 in turn, for each row r
// the run's columns share.
template <int W>
void Scatter(const int* rows, const double* const* columns, const double* yc, int count,
             double* y) {
  for (int t = 0; t < count; ++t) {
    double v = y[rows[t]];
    for (int c = 0; c < W; ++c) v -= columns[c][t] * yc[c];
    y[rows[t]] = v;
  }
}

}  // namespace

SparseLdlt::SparseLdlt(const Eigen::SparseMatrix<double>& a) { compute(a); }

SparseLdlt& SparseLdlt::compute(const Eigen::SparseMatrix<double>& a) {
  analyzePattern(a);
  factorize(a);
  return *this;
}

void SparseLdlt::analyzePattern(const Eigen::SparseMatrix<double>& a) {
  EigenSparseLdlt::analyzePattern(a);
  analysed_nonzeros_ = a.nonZeros();
  const int n = static_cast<int>(a.cols());
  const int* lp = m_matrix.outerIndexPtr();
  // Column i's pattern is {i+1} and column i+1's iff i+1 is its parent in
  // the elimination tree (its first row below the diagonal) and it has one
  // entry more (the filled graph: column i's rows below i+1 are among
  // column i+1's).
  run_.assign(static_cast<size_t>(n), 1);
  for (int i = n - 2; i >= 0; --i) {
    if (m_parent[i] == i + 1 && lp[i + 1] - lp[i] == lp[i + 2] - lp[i + 1] + 1) {
      run_[i] = std::min(run_[i + 1] + 1, kMaxRun);
    }
  }
  y_.assign(static_cast<size_t>(n), 0.0);
  // Each row's pattern in topological order (the numeric factorization's
  // order), once: a walk up the elimination tree from each entry of A's
  // column k above the diagonal.
  std::vector<int> stack(static_cast<size_t>(n));
  std::vector<int> tags(static_cast<size_t>(n));
  row_begin_.assign(1, 0);
  row_patterns_.clear();
  row_patterns_.reserve(static_cast<size_t>(m_matrix.nonZeros()));
  for (int k = 0; k < n; ++k) {
    int top = n;
    tags[k] = k;
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, k); it; ++it) {
      int i = static_cast<int>(it.index());
      if (i > k) continue;
      int length = 0;
      for (; tags[i] != k; i = m_parent[i]) {
        stack[length++] = i;
        tags[i] = k;
      }
      while (length > 0) stack[--top] = stack[--length];
    }
    row_patterns_.insert(row_patterns_.end(), stack.begin() + top, stack.end());
    row_begin_.push_back(static_cast<int>(row_patterns_.size()));
  }
}

int SparseLdlt::EliminateRun(int k, const int* pattern, int top, int length, double& d) {
  const int* lp = m_matrix.outerIndexPtr();
  int* li = m_matrix.innerIndexPtr();
  double* lx = m_matrix.valuePtr();
  int* count = m_nonZerosPerCol.data();
  const double* diag = m_diag.data();
  double* y = y_.data();
  const int i = pattern[top];
  int w = 1;
  while (w < run_[i] && top + w < length && pattern[top + w] == i + w) ++w;
  // Column i+c holds rows i+c+1, ..., i+w-1 first, then the rows R that all
  // the run's columns hold. Those first: y_(i+c) is then final.
  double yc[kMaxRun];
  const double* columns[kMaxRun];
  for (int c = 0; c < w; ++c) {
    const int column = i + c;
    yc[c] = y[column];
    y[column] = 0.0;
    const int head = w - 1 - c;
    for (int p = lp[column]; p < lp[column] + head; ++p) y[li[p]] -= lx[p] * yc[c];
    columns[c] = lx + lp[column] + head;
  }
  const int shared = count[i] - (w - 1);
  const int* rows = li + lp[i] + (w - 1);
  // A switch, so that each Scatter<W> is inlined: a table of function
  // pointers instead made the factorization 11% slower.
  switch (w) {
    case 1:
      Scatter<1>(rows, columns, yc, shared, y);
      break;
    case 2:
      Scatter<2>(rows, columns, yc, shared, y);
      break;
    case 3:
      Scatter<3>(rows, columns, yc, shared, y);
      break;
    case 4:
      Scatter<4>(rows, columns, yc, shared, y);
      break;
    case 5:
      Scatter<5>(rows, columns, yc, shared, y);
      break;
    case 6:
      Scatter<6>(rows, columns, yc, shared, y);
      break;
    case 7:
      Scatter<7>(rows, columns, yc, shared, y);
      break;
    default:
      Scatter<kMaxRun>(rows, columns, yc, shared, y);
      break;
  }
  for (int c = 0; c < w; ++c) {  // L_k,(i+c) and D_kk's terms, in the run's order
    const int column = i + c;
    const double l_kc = yc[c] / diag[column];
    d -= l_kc * yc[c];
    const int p = lp[column] + count[column]++;
    li[p] = k;
    lx[p] = l_kc;
  }
  return w;
}

void SparseLdlt::factorize(const Eigen::SparseMatrix<double>& a) {
  eigen_assert(m_analysisIsOk && a.rows() == a.cols() && a.cols() == m_parent.size() &&
               a.nonZeros() == analysed_nonzeros_);
  const int size = static_cast<int>(a.cols());
  // y is zero between rows: each y_r that row k writes is in row k's
  // pattern, read and cleared later in the row.
  double* y = y_.data();
  m_diag.resize(size);
  bool ok = true;
  for (int k = 0; k < size; ++k) {
    y[k] = 0.0;
    m_nonZerosPerCol[k] = 0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, k); it; ++it) {
      if (it.index() <= k) y[it.index()] += it.value();
    }
    double d = y[k] * m_shiftScale + m_shiftOffset;
    y[k] = 0.0;
    const int* pattern = row_patterns_.data() + row_begin_[k];
    const int length = row_begin_[k + 1] - row_begin_[k];
    for (int top = 0; top < length;) top += EliminateRun(k, pattern, top, length, d);
    m_diag[k] = d;
    if (d == 0.0) {
      ok = false;
      break;
    }
  }
  m_info = ok ? Eigen::Success : Eigen::NumericalIssue;
  m_factorizationIsOk = true;
}

}  // namespace dclipse::filters
