#include "filters/selected_inversion.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace dclipse::filters {
namespace {

// Z's strict lower triangle into z, which has the pattern of the unit lower
// triangular l (its strict lower triangle), and Z's diagonal, by the
// recursion of the file comment, a column at a time from the last.
void Takahashi(const Eigen::SparseMatrix<double>& l, const Eigen::VectorXd& d,
               Eigen::SparseMatrix<double>& z, Eigen::VectorXd& z_diagonal) {
  // The raw arrays below assume exactly filled columns (SparseLdlt's L
  // is compressed).
  eigen_assert(l.isCompressed() && z.isCompressed());
  const int n = static_cast<int>(l.cols());
  const int* outer = l.outerIndexPtr();
  const int* rows = l.innerIndexPtr();
  const double* lx = l.valuePtr();
  double* zx = z.valuePtr();
  z_diagonal.resize(n);
  std::vector<double> y(n);  // Z_{C_j, C_j} L_{C_j, j}
  for (int j = n - 1; j >= 0; --j) {
    const int begin = outer[j];
    const int count = outer[j + 1] - begin;
    std::fill_n(y.begin(), count, 0.0);
    for (int t = 0; t < count; ++t) {
      const int k = rows[begin + t];
      const double l_kj = lx[begin + t];
      // C_j's rows after k are among C_k's (the filled graph), both sorted:
      // one walk down column k meets them in order, and stops past C_j's
      // last. y[t] is summed in a register (s > t: no other term of this
      // walk writes it), in the order of the walk.
      double y_t = y[t] + z_diagonal[k] * l_kj;
      const int last_row = rows[begin + count - 1];
      int s = t + 1;
      for (int q = outer[k]; q < outer[k + 1] && rows[q] <= last_row; ++q) {  // Z_ik, i > k
        if (rows[q] != rows[begin + s]) continue;
        y[s] += zx[q] * l_kj;
        y_t += zx[q] * lx[begin + s];
        ++s;
      }
      eigen_assert(s == count);
      y[t] = y_t;
    }
    double z_jj = 1.0 / d[j];
    for (int t = 0; t < count; ++t) {
      zx[begin + t] = -y[t];
      z_jj += lx[begin + t] * y[t];
    }
    z_diagonal[j] = z_jj;
  }
}

}  // namespace

bool PassesPivotTest(const SparseLdlt& ldlt, const Eigen::SparseMatrix<double>& h,
                     double min_pivot_ratio) {
  const Eigen::VectorXd& d = ldlt.vectorD();
  const Eigen::VectorXd diagonal = h.diagonal();
  for (int i = 0; i < diagonal.size(); ++i) {
    if (!(d[i] > min_pivot_ratio * diagonal[i])) return false;
  }
  return true;
}

std::optional<SelectedInverse> SelectedInverse::Compute(const Eigen::SparseMatrix<double>& h,
                                                        double min_pivot_ratio) {
  const SparseLdlt ldlt(h);
  if (ldlt.info() != Eigen::Success || !PassesPivotTest(ldlt, h, min_pivot_ratio)) {
    return std::nullopt;
  }
  return FromFactorization(ldlt);
}

SelectedInverse SelectedInverse::FromFactorization(const SparseLdlt& ldlt) {
  const Eigen::SparseMatrix<double>& l = ldlt.matrixL().nestedExpression();
  SelectedInverse out;
  out.z_ = l;
  Takahashi(l, ldlt.vectorD(), out.z_, out.z_diagonal_);
  return out;
}

double SelectedInverse::Entry(int i, int j) const {
  if (i == j) return z_diagonal_[i];
  const int row = std::max(i, j);
  const int col = std::min(i, j);
  const int* begin = z_.innerIndexPtr() + z_.outerIndexPtr()[col];
  const int* end = z_.innerIndexPtr() + z_.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(begin, end, row);
  if (it == end || *it != row) {
    throw std::logic_error("SelectedInverse: entry (" + std::to_string(i) + ", " +
                           std::to_string(j) + ") of H^-1 is off the factor's pattern");
  }
  return z_.valuePtr()[it - z_.innerIndexPtr()];
}

Eigen::MatrixXd SelectedInverse::Block(int row, int col, int rows, int cols) const {
  Eigen::MatrixXd block(rows, cols);
  for (int c = 0; c < cols; ++c) {
    for (int r = 0; r < rows; ++r) block(r, c) = Entry(row + r, col + c);
  }
  return block;
}

}  // namespace dclipse::filters
