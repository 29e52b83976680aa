#include "filters/ekf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <variant>

#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "filters/chi_square.h"

namespace dclipse::filters {

namespace {

using Eigen::Index;

bool IsSymmetric(const Eigen::MatrixXd& p) {
  const double scale = std::max(1e-300, p.cwiseAbs().maxCoeff());
  return (p - p.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale;
}

// True if every entry is finite. x * 0 is NaN exactly for an infinite or NaN
// x, and NaN survives the sum, which Eigen vectorizes (allFinite() compares
// entry by entry, several times slower on the hot path).
template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& x) {
  return x.size() == 0 || !std::isnan((x.derived().array() * 0.0).sum());
}

// What Predict checks of a square process noise q: finite, max |q_ij - q_ji|
// (IsSymmetric(q) is asymmetry <= 1e-9 max(1e-300, scale)), max |q_ij| and
// the least diagonal entry. Only the asymmetry needs the pairs (q_ij, q_ji);
// the rest are vectorized passes.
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
  summary.scale = q.cwiseAbs().maxCoeff();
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
// not finite. One pass down the columns, which the compiler vectorizes;
// `sums` is scratch.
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

const lie::CompositeState::Block* FindBlock(const lie::CompositeState& x,
                                            const lie::BlockKey& key) {
  for (const lie::CompositeState::Block& block : x.blocks()) {
    if (block.key == key) return &block;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------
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

enum class Accumulate { kAssign, kAdd };

// One tile: kCols columns, kPackets packets of kLanes rows at 0, kLanes, ..
// and the last one at `last`.
template <int kLanes, int kPackets, int kCols>
void Tile(const double* x, const Index* x_offsets, const double* w, const Index* w_offsets,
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
void TileRows(const double* x, const Index* x_offsets, int rows, const double* w,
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

void MultiplyTransposed(const double* x, const Index* x_offsets, int rows, const double* w,
                        const Index* w_offsets, Index w_stride, int cols, int depth,
                        bool skip_zeros, double* y, Index ldy, Accumulate mode) {
  for (int c0 = 0; c0 < cols; c0 += 3) {
    const double* wc = w + c0 * w_stride;
    double* yc = y + c0 * ldy;
    switch (std::min(3, cols - c0)) {
      case 3:
        TileRows<3>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy, mode);
        break;
      case 2:
        TileRows<2>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy, mode);
        break;
      default:
        TileRows<1>(x, x_offsets, rows, wc, w_offsets, w_stride, depth, skip_zeros, yc, ldy, mode);
        break;
    }
  }
}

}  // namespace

long EkfStats::TotalRejected() const {
  long total = 0;
  for (const auto& [key, count] : rejected) total += count;
  return total;
}

void CheckCovariance(const Eigen::MatrixXd& p, int n, const std::string& what) {
  if (p.rows() != n || p.cols() != n) {
    throw std::invalid_argument(what + ": expected a " + std::to_string(n) + "x" +
                                std::to_string(n) + " covariance, got " + std::to_string(p.rows()) +
                                "x" + std::to_string(p.cols()));
  }
  if (!p.allFinite()) throw std::invalid_argument(what + ": covariance has non-finite entries");
  if (!IsSymmetric(p)) throw std::invalid_argument(what + ": covariance is not symmetric");
  if (n > 0 && Eigen::LLT<Eigen::MatrixXd>(p).info() != Eigen::Success) {
    throw std::invalid_argument(what + ": covariance is not positive definite");
  }
}

Ekf::Ekf(lie::CompositeState x0, Eigen::MatrixXd p0, double t0, EkfOptions options)
    : x_(std::move(x0)), p_(std::move(p0)), t_(t0), options_(std::move(options)) {
  if (!std::isfinite(t0)) throw std::invalid_argument("Ekf: initial time is not finite");
  CheckCovariance(p_, x_.Dim(), "Ekf initial covariance");
  // Predict and Update keep P exactly symmetric; start it so.
  p_ = 0.5 * (p_ + p_.transpose()).eval();
}

void Ekf::Count(const std::string& type, const std::string& reason, const std::string& detail) {
  ++stats_.rejected[type + "/" + reason];
  if (reason == "gated") {
    VLOG(1) << "Ekf: " << type << " gated: " << detail;
  } else {
    LOG_FIRST_N(WARNING, 20) << "Ekf: rejected " << type << " (" << reason << "): " << detail;
  }
}

bool Ekf::AdvanceTime(double t) {
  if (!std::isfinite(t) || t < t_ - options_.time_tolerance_s) return false;
  t_ = std::max(t_, t);
  return true;
}

bool Ekf::Predict(const Propagation& propagation, double t) {
  if (!std::isfinite(t) || t < t_ - options_.time_tolerance_s) {
    Count("propagation", "older_than_filter",
          "t = " + std::to_string(t) + " < filter time " + std::to_string(t_));
    return false;
  }
  if (propagation.keys.size() != propagation.values.size()) {
    Count("propagation", "malformed", "keys and values differ in number");
    return false;
  }
  std::vector<int>& indices = scratch_.indices;
  indices.clear();
  for (size_t i = 0; i < propagation.keys.size(); ++i) {
    const lie::BlockKey& key = propagation.keys[i];
    const lie::CompositeState::Block* block = FindBlock(x_, key);
    if (block == nullptr) {
      Count("propagation", "unknown_block", lie::ToString(key));
      return false;
    }
    if (std::find(propagation.keys.begin(), propagation.keys.begin() + i, key) !=
        propagation.keys.begin() + i) {
      Count("propagation", "malformed", "block " + lie::ToString(key) + " is named twice");
      return false;
    }
    if (block->value.index() != propagation.values[i].index() ||
        lie::TangentDim(propagation.values[i]) != block->dim) {
      Count("propagation", "malformed", "block " + lie::ToString(key) + " changes group or size");
      return false;
    }
    const int ambient = lie::AmbientSize(propagation.values[i]);
    const double* data = lie::AmbientData(propagation.values[i]);
    if (!AllFinite(Eigen::Map<const Eigen::VectorXd>(data, ambient))) {
      Count("propagation", "non_finite", "new value of " + lie::ToString(key));
      return false;
    }
    for (int k = 0; k < block->dim; ++k) indices.push_back(block->offset + k);
  }
  const int d = static_cast<int>(indices.size());
  const Eigen::MatrixXd& a = propagation.jacobian;
  const Eigen::MatrixXd& q = propagation.noise;
  if (a.rows() != d || a.cols() != d || q.rows() != d || q.cols() != d) {
    Count("propagation", "malformed",
          "Jacobian or noise is not " + std::to_string(d) + "x" + std::to_string(d));
    return false;
  }
  // The products read A and P and write scratch only, so they may run before
  // the checks of A and Q; running them first gives their stores time to
  // land before WritePropagated loads them. P changes only after the checks.
  MultiplyCovariance(a);
  const NoiseSummary noise = Summarize(q);
  if (!AllFinite(a) || !noise.finite) {
    Count("propagation", "non_finite", "Jacobian or noise");
    return false;
  }
  if (noise.asymmetry > 1e-9 * std::max(1e-300, noise.scale) || noise.min_diagonal < 0.0) {
    Count("propagation", "bad_noise", "process noise is not symmetric PSD");
    return false;
  }
  // P stays exactly symmetric only if what is added to it is.
  if (noise.asymmetry == 0.0) {
    WritePropagated(q);
  } else {
    scratch_.q = 0.5 * (q + q.transpose());
    WritePropagated(scratch_.q);
  }

  for (size_t i = 0; i < propagation.keys.size(); ++i) {
    std::visit(
        [&](const auto& v) {
          using G = typename std::decay_t<decltype(v)>::Group;
          x_.Set<G>(propagation.keys[i], v.element);
        },
        propagation.values[i]);
  }
  t_ = std::max(t_, t);
  ++stats_.predictions;
  return true;
}

// P <- F P F^T + Q with F = I outside the propagated indices I (in the
// propagation's order). Only the rows M of A that are not the identity's
// change anything: with A_M those rows and J = I_M their state indices,
//   PA = P(:, I) A_M^T                                  (n x m),
//   P'(:, J) = PA,  P'(J, :) = PA^T,  P'(J, J) = A_M PA(I, :),
// and then P'(I, I) += Q. The first product skips A's zero blocks; the
// second is symmetric, computed below its diagonal and mirrored, so P stays
// exactly symmetric for a symmetric Q. MultiplyCovariance computes the
// products into scratch, WritePropagated writes P'.
void Ekf::MultiplyCovariance(const Eigen::MatrixXd& a) {
  Scratch& s = scratch_;
  const std::vector<int>& indices = s.indices;
  const int n = x_.Dim();
  const int d = static_cast<int>(indices.size());
  FindMovedRows(a, &s.row_sums, &s.moved);
  s.moved_indices.clear();
  for (int i : s.moved) s.moved_indices.push_back(indices[i]);
  const int m = static_cast<int>(s.moved.size());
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
    s.pat.resize(n, m);
    MultiplyTransposed(p_.data(), s.x_offsets.data(), n, a_moved, s.w_offsets.data(), 1, m, d,
                       /*skip_zeros=*/true, s.pat.data(), n, Accumulate::kAssign);
    // A_M PA(I, :), three columns at a time from the diagonal down.
    for (int k = 0; k < d; ++k) {
      s.x_offsets[k] = k * a_moved_ld;
      s.w_offsets[k] = indices[k];
    }
    s.apat.resize(m, m);
    for (int c0 = 0; c0 < m; c0 += 3) {
      MultiplyTransposed(a_moved + c0, s.x_offsets.data(), m - c0, s.pat.data() + Index{c0} * n,
                         s.w_offsets.data(), n, std::min(3, m - c0), d, /*skip_zeros=*/false,
                         s.apat.data() + c0 + Index{c0} * m, m, Accumulate::kAssign);
    }
    s.apat.triangularView<Eigen::StrictlyUpper>() = s.apat.transpose();
  }
}

void Ekf::WritePropagated(const Eigen::MatrixXd& q) {
  const Scratch& s = scratch_;
  const std::vector<int>& indices = s.indices;
  const int d = static_cast<int>(indices.size());
  const int m = static_cast<int>(s.moved.size());
  const int o = d > 0 ? indices.front() : 0;
  const bool contiguous = d > 0 && indices.back() - o == d - 1 &&
                          std::is_sorted(indices.begin(), indices.end()) &&
                          (m == 0 || s.moved.back() - s.moved.front() == m - 1);
  if (contiguous) {
    WriteContiguous(q);
  } else {
    WriteScattered(q);
  }
}

void Ekf::WriteContiguous(const Eigen::MatrixXd& q) {
  // I = [o, e) in order and I_M = [mo, me) within it: P' column by column,
  // each changed entry written once.
  //   column in I_M: [0, o) PA; [o, mo) PA + Q; [mo, me) A_M PA(I, :) + Q;
  //                  [me, e) PA + Q; [e, n) PA;
  //   other column in I: [o, mo) P + Q; [mo, me) PA^T + Q; [me, e) P + Q;
  //   column outside I: [mo, me) PA^T.
  // Plain loops: these segments are a few entries long, where Eigen's
  // per-expression setup would cost more than the copies.
  const Scratch& s = scratch_;
  const Index n = x_.Dim();
  const Index d = static_cast<Index>(s.indices.size());
  const Index m = static_cast<Index>(s.moved.size());
  const Index o = s.indices.front();
  const Index e = o + d;
  const Index mo = m > 0 ? s.indices[s.moved.front()] : o;
  const Index me = mo + m;
  const double* pat = s.pat.data();
  const double* apat = s.apat.data();
  for (Index j = 0; j < n; ++j) {
    double* column = p_.data() + j * n;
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

void Ekf::WriteScattered(const Eigen::MatrixXd& q) {
  // Columns, rows, the block where they cross, then Q.
  const Scratch& s = scratch_;
  const int d = static_cast<int>(s.indices.size());
  const int m = static_cast<int>(s.moved.size());
  for (int c = 0; c < m; ++c) p_.col(s.moved_indices[c]) = s.pat.col(c);
  for (int c = 0; c < m; ++c) p_.row(s.moved_indices[c]) = s.pat.col(c).transpose();
  p_(s.moved_indices, s.moved_indices) = s.apat;
  for (int l = 0; l < d; ++l) {
    for (int k = 0; k < d; ++k) p_(s.indices[k], s.indices[l]) += q(k, l);
  }
}

double Ekf::GateThreshold(const std::string& type, int dof) const {
  const auto it = options_.gate_probability.find(type);
  const double probability =
      it != options_.gate_probability.end() ? it->second : options_.default_gate_probability;
  if (probability >= 1.0) return std::numeric_limits<double>::infinity();
  const auto key = std::make_pair(type, dof);
  const auto cached = threshold_cache_.find(key);
  if (cached != threshold_cache_.end()) return cached->second;
  const double threshold = ChiSquareQuantile(probability, dof);
  threshold_cache_[key] = threshold;
  return threshold;
}

UpdateResult Ekf::Update(const factors::Factor& factor, double t) {
  UpdateResult result;
  const std::string type = factor.type();
  const auto reject = [&](const std::string& reason, const std::string& detail) {
    Count(type, reason, detail);
    result.status = reason == "gated" ? UpdateStatus::kGated : UpdateStatus::kRejected;
    result.reason = reason + ": " + detail;
    return result;
  };
  if (!std::isfinite(t)) return reject("non_finite_time", "measurement time is not finite");
  if (t < t_ - options_.time_tolerance_s) {
    return reject("older_than_filter", "measured at t = " + std::to_string(t) +
                                           " s, filter is at " + std::to_string(t_) + " s");
  }
  const Eigen::VectorXd y = factor.measurement();
  if (!AllFinite(y)) return reject("non_finite_measurement", "measurement is not finite");

  // Gather the blocks the factor touches.
  Scratch& s = scratch_;
  const auto& specs = factor.blocks();
  s.parameters.clear();
  s.offsets.clear();
  int total_dof = 0;
  for (const factors::BlockSpec& spec : specs) {
    const lie::CompositeState::Block* block = FindBlock(x_, spec.key);
    if (block == nullptr) {
      throw std::invalid_argument("Ekf::Update: " + type + " factor names block " +
                                  lie::ToString(spec.key) + ", which the state does not hold");
    }
    if (lie::KindOf(block->value) != spec.kind || block->dim != spec.dof) {
      throw std::invalid_argument("Ekf::Update: " + type + " factor expects block " +
                                  lie::ToString(spec.key) + " of another group or size");
    }
    s.parameters.push_back(lie::AmbientData(block->value));
    s.offsets.push_back(block->offset);
    total_dof += spec.dof;
  }
  const int m = factor.num_residuals();
  s.residual.resize(m);
  s.jacobian.resize(static_cast<size_t>(m) * total_dof);
  s.jacobian_ptrs.clear();
  for (size_t i = 0, start = 0; i < specs.size(); start += m * specs[i].dof, ++i) {
    s.jacobian_ptrs.push_back(s.jacobian.data() + start);
  }
  if (!factor.Evaluate(s.parameters.data(), s.residual.data(), s.jacobian_ptrs.data())) {
    return reject("evaluation_failed", "the residual is undefined at the estimate");
  }
  if (!AllFinite(s.residual)) return reject("non_finite_residual", "residual is not finite");
  if (!AllFinite(Eigen::Map<const Eigen::VectorXd>(s.jacobian.data(), m * total_dof))) {
    return reject("non_finite_jacobian", "Jacobian is not finite");
  }

  // P H^T from the touched columns only: block i adds P(:, block i) H_i^T,
  // H_i row-major m x dof_i.
  const int n = x_.Dim();
  s.pht.resize(n, m);
  if (specs.empty()) s.pht.setZero();
  for (size_t i = 0; i < specs.size(); ++i) {
    const int dof = specs[i].dof;
    s.x_offsets.resize(dof);
    s.w_offsets.resize(dof);
    for (int k = 0; k < dof; ++k) {
      s.x_offsets[k] = Index{s.offsets[i] + k} * n;
      s.w_offsets[k] = k;
    }
    MultiplyTransposed(p_.data(), s.x_offsets.data(), n, s.jacobian_ptrs[i], s.w_offsets.data(),
                       dof, m, dof, /*skip_zeros=*/true, s.pht.data(), n,
                       i == 0 ? Accumulate::kAssign : Accumulate::kAdd);
  }
  // S = H P H^T + R.
  s.s = factor.noise().covariance();
  for (size_t i = 0; i < specs.size(); ++i) {
    const int dof = specs[i].dof;
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        h(s.jacobian_ptrs[i], m, dof);
    s.s.noalias() += h * s.pht.middleRows(s.offsets[i], dof);
  }

  // K = P H^T S^-1, delta = -K r0, P <- P - K S K^T = P - C C^T with
  // C = P H^T L^-T (S = L L^T), as m rank-one updates: each entry is then
  // computed once from c_i c_j = c_j c_i, and P stays exactly symmetric.
  s.delta.resize(n);
  const double threshold = GateThreshold(type, m);
  if (m == 1) {
    const double s00 = s.s(0, 0);
    // As the LLT of a 1x1 matrix: a NaN passes here and is gated.
    if (s00 <= 0.0) {
      return reject("innovation_not_pd", "innovation covariance is not positive definite");
    }
    const double r0 = s.residual(0);
    result.nis = r0 * (r0 / s00);
    if (!(result.nis <= threshold)) {
      return reject("gated",
                    "NIS " + std::to_string(result.nis) + " > " + std::to_string(threshold));
    }
    s.delta.noalias() = (-r0 / s00) * s.pht.col(0);
    s.pht.col(0) /= std::sqrt(s00);
    p_.noalias() -= s.pht.col(0) * s.pht.col(0).transpose();
  } else {
    s.s = 0.5 * (s.s + s.s.transpose()).eval();
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(s.s);
    if (llt.info() != Eigen::Success) {
      return reject("innovation_not_pd", "innovation covariance is not positive definite");
    }
    // w = L^-1 r0, so that the NIS is |w|^2 and delta = -C w.
    Eigen::VectorXd w = s.residual;
    llt.matrixL().solveInPlace(w);
    result.nis = w.squaredNorm();
    if (!(result.nis <= threshold)) {
      return reject("gated",
                    "NIS " + std::to_string(result.nis) + " > " + std::to_string(threshold));
    }
    llt.matrixU().solveInPlace<Eigen::OnTheRight>(s.pht);
    s.delta.noalias() = -s.pht * w;
    for (int l = 0; l < m; ++l) p_.noalias() -= s.pht.col(l) * s.pht.col(l).transpose();
  }
  x_.PlusInPlace(s.delta);
  t_ = std::max(t_, t);
  ++stats_.updates_applied;
  result.status = UpdateStatus::kApplied;
  return result;
}

void Ekf::AddBlock(const lie::BlockKey& key, const lie::BlockValue& value,
                   const Eigen::MatrixXd& covariance, const Eigen::MatrixXd& cross_covariance) {
  const int d = lie::TangentDim(value);
  CheckCovariance(covariance, d, "Ekf::AddBlock " + lie::ToString(key));
  const int n = x_.Dim();
  Eigen::MatrixXd cross =
      cross_covariance.size() == 0 ? Eigen::MatrixXd::Zero(n, d) : cross_covariance;
  if (cross.rows() != n || cross.cols() != d || !cross.allFinite()) {
    throw std::invalid_argument("Ekf::AddBlock " + lie::ToString(key) +
                                ": cross-covariance must be a finite " + std::to_string(n) + "x" +
                                std::to_string(d) + " matrix");
  }
  Eigen::MatrixXd p(n + d, n + d);
  p << p_, cross, cross.transpose(), 0.5 * (covariance + covariance.transpose());
  CheckCovariance(p, n + d, "Ekf::AddBlock " + lie::ToString(key) + " joint");
  x_.AddValue(key, value);
  p_ = std::move(p);
}

void Ekf::RemoveBlock(const lie::BlockKey& key) {
  const auto& block = x_.GetBlock(key);
  std::vector<int> keep;
  for (int i = 0; i < x_.Dim(); ++i) {
    if (i < block.offset || i >= block.offset + block.dim) keep.push_back(i);
  }
  p_ = p_(keep, keep).eval();
  x_.Remove(key);
}

Belief Ekf::Marginal(const std::vector<lie::BlockKey>& keys) const {
  const std::vector<int> indices = x_.TangentIndices(keys);
  return {x_.Subset(keys), p_(indices, indices)};
}

void Ekf::SetBelief(const lie::CompositeState& x, const Eigen::MatrixXd& p) {
  if (!x_.SameLayout(x)) {
    throw std::invalid_argument("Ekf::SetBelief: the new state has a different layout");
  }
  CheckCovariance(p, x.Dim(), "Ekf::SetBelief");
  x_ = x;
  p_ = 0.5 * (p + p.transpose());
}

}  // namespace dclipse::filters
