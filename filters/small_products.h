// Small dense kernels of the EKF's hot paths (filters/ekf.cc and
// filters/covariance_propagation.cc); internal to filters/. Inline: each
// call site is compiled with its own constant strides, flags and modes.
#ifndef DCLIPSE_FILTERS_SMALL_PRODUCTS_H_
#define DCLIPSE_FILTERS_SMALL_PRODUCTS_H_

#include <algorithm>
#include <type_traits>

#include <glog/logging.h>
#include <Eigen/Core>

namespace dclipse::filters::internal {

// Whether MultiplyTransposed assigns Y = X W^T or accumulates Y += X W^T.
enum class Accumulate { kAssign, kAdd };

namespace detail {

using Eigen::Index;

// One tile: kCols columns, kPackets packets of kLanes rows at 0, kLanes, ..
// and the last one at `last`.
template <int kLanes, int kPackets, int kCols>
inline void Tile(const double* x, const Index* x_offsets, const double* w, const Index* w_offsets,
                 Index w_stride, int depth, bool skip_zeros, double* y, Index ldy, Index last,
                 Accumulate mode) {
  using Chunk = Eigen::Matrix<double, kLanes, 1>;
  const auto row = [last](int p) -> Index { return p == kPackets - 1 ? last : Index{kLanes} * p; };
  Chunk acc[kCols][kPackets];
  for (int c = 0; c < kCols; ++c) {
    for (int p = 0; p < kPackets; ++p) {
      if (mode == Accumulate::kAssign) {
        acc[c][p].setZero();
      } else {
        acc[c][p] = Eigen::Map<const Chunk>(y + c * ldy + row(p));
      }
    }
  }
  for (int k = 0; k < depth; ++k) {
    double weights[kCols];
    bool zero = true;
    for (int c = 0; c < kCols; ++c) {
      weights[c] = w[w_offsets[k] + c * w_stride];
      zero &= weights[c] == 0.0;
    }
    if (skip_zeros && zero) continue;
    const double* xk = x + x_offsets[k];
    for (int p = 0; p < kPackets; ++p) {
      const Chunk xp = Eigen::Map<const Chunk>(xk + row(p));
      for (int c = 0; c < kCols; ++c) acc[c][p].noalias() += weights[c] * xp;
    }
  }
  for (int c = 0; c < kCols; ++c) {
    for (int p = 0; p < kPackets; ++p) Eigen::Map<Chunk>(y + c * ldy + row(p)) = acc[c][p];
  }
}

// All rows of one tile of kCols columns.
template <int kCols>
inline void TileRows(const double* x, const Index* x_offsets, int rows, const double* w,
                     const Index* w_offsets, Index w_stride, int depth, bool skip_zeros, double* y,
                     Index ldy, Accumulate mode) {
  const auto tile = [&](auto lanes, auto packets, int first, Index last) {
    Tile<decltype(lanes)::value, decltype(packets)::value, kCols>(
        x + first, x_offsets, w, w_offsets, w_stride, depth, skip_zeros, y + first, ldy, last,
        mode);
  };
  using L1 = std::integral_constant<int, 1>;
  using L2 = std::integral_constant<int, 2>;
  using L3 = std::integral_constant<int, 3>;
  using L4 = std::integral_constant<int, 4>;
  int i = 0;
  // Sixteen rows at a time while the rest can still be covered by whole or
  // overlapping packets of one tile.
  for (; rows - i >= 20; i += 16) tile(L4{}, L4{}, i, 12);
  if (rows - i > 16) {
    tile(L4{}, L2{}, i, 4);
    i += 8;
  }
  const int rest = rows - i;
  const Index last = rest - 4;
  switch (rows >= 4 ? (rest + 3) / 4 : -rest) {
    case 0:
      break;
    case 1:
      tile(L4{}, L1{}, i, last);
      break;
    case 2:
      tile(L4{}, L2{}, i, last);
      break;
    case 3:
      tile(L4{}, L3{}, i, last);
      break;
    case 4:
      tile(L4{}, L4{}, i, last);
      break;
    // Fewer than four rows in all: one short chunk.
    case -1:
      tile(L1{}, L1{}, 0, 0);
      break;
    case -2:
      tile(L2{}, L1{}, 0, 0);
      break;
    case -3:
      tile(L3{}, L1{}, 0, 0);
      break;
    default:
      LOG(FATAL) << "unreachable";
  }
}

}  // namespace detail

// Y = X W^T (or Y += X W^T) for the small, strided operands of Predict and
// Update, where Eigen's general product spends more time packing and
// dispatching than multiplying (a 15-dimensional IMU step is 15 x 15 x 9),
// and where X's columns are scattered columns of P and W's zeros come in
// blocks (the process Jacobian of a pose is block-sparse).
//
// X is rows x depth, column k at x + x_offsets[k]; W is cols x depth with
// W(c, k) = w[w_offsets[k] + c * w_stride]; Y is column-major with leading
// dimension ldy. Columns of Y go three at a time, and with `skip_zeros` a
// depth index whose three weights are all zero is skipped in that tile (a
// branch that repeats from one step to the next, so it is predicted). Rows
// go in packets of four; a row count that is not a multiple of four is
// covered by letting the last packet overlap the one before it. The
// overlapping lanes compute the same value in the same order, and
// accumulating tiles load Y before storing anything, so storing a lane twice
// is harmless.
inline void MultiplyTransposed(const double* x, const Eigen::Index* x_offsets, int rows,
                               const double* w, const Eigen::Index* w_offsets,
                               Eigen::Index w_stride, int cols, int depth, bool skip_zeros,
                               double* y, Eigen::Index ldy, Accumulate mode) {
  for (int c0 = 0; c0 < cols; c0 += 3) {
    const double* wc = w + c0 * w_stride;
    double* yc = y + c0 * ldy;
    switch (std::min(3, cols - c0)) {
      case 3:
        detail::TileRows<3>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy,
                            mode);
        break;
      case 2:
        detail::TileRows<2>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy,
                            mode);
        break;
      default:
        detail::TileRows<1>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy,
                            mode);
        break;
    }
  }
}

// P <- P - c c^T for a column-major n x n matrix P with leading dimension
// ld: the EKF update's rank-one step, n^2 of its multiply-subtracts. Each
// entry is p_ij - c_i c_j, one product and one subtraction as Eigen's outer
// product computes it (no fused multiply-add unless the whole build has
// one), so that the result is the same on every instruction set. Out of
// line, in an AVX2 and a baseline clone chosen when the program loads: a
// baseline x86-64 build (the default) then still runs four lanes where the
// CPU has them.
void SubtractOuterProduct(const double* c, Eigen::Index n, double* p, Eigen::Index ld);

}  // namespace dclipse::filters::internal

#endif  // DCLIPSE_FILTERS_SMALL_PRODUCTS_H_
