// Fixed-size views of the Jacobian buffers a Factor writes: Factor::Evaluate
// hands out row-major num_residuals x dof arrays (factors/factor.h).
#ifndef DCLIPSE_FACTORS_JACOBIAN_H_
#define DCLIPSE_FACTORS_JACOBIAN_H_

#include <Eigen/Core>

namespace dclipse::factors {

// A Rows x Cols matrix stored row by row. Eigen forbids the RowMajor flag on
// column vectors, whose storage is the same either way.
template <int Rows, int Cols>
using RowMajorJacobian =
    Eigen::Matrix<double, Rows, Cols, (Cols == 1 && Rows != 1) ? Eigen::ColMajor : Eigen::RowMajor>;

// A writable view of a Jacobian buffer.
template <int Rows, int Cols>
Eigen::Map<RowMajorJacobian<Rows, Cols>> MapJacobian(double* data) {
  return Eigen::Map<RowMajorJacobian<Rows, Cols>>(data);
}

// The same for sizes known at run time.
using DynamicRowMajorJacobian =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
inline Eigen::Map<DynamicRowMajorJacobian> MapJacobian(double* data, int rows, int cols) {
  return Eigen::Map<DynamicRowMajorJacobian>(data, rows, cols);
}

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_JACOBIAN_H_
