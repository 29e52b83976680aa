#include "filters/ekf.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "filters/chi_square.h"
#include "filters/small_products.h"
#include "lie/matrix_checks.h"

namespace dclipse::filters {

namespace {

using Eigen::Index;
using internal::Accumulate;
using internal::MultiplyTransposed;
using internal::SubtractOuterProduct;
using lie::AllFinite;
using VectorMap = Eigen::Map<const Eigen::VectorXd>;

// A rejection's detail "<what> has non-finite entries: entry ...", out of
// line so that the hot paths do not carry it.
[[gnu::cold, gnu::noinline]] std::string NonFiniteDetail(
    std::string_view what, const Eigen::Ref<const Eigen::VectorXd>& x) {
  return std::string(what) + " " + lie::CheckFinite(x).detail;
}

// S <- (S + S^T) / 2 for a square S, without a temporary: each pair's value
// computed once, as 0.5 * (s_ij + s_ji), and stored at both places.
void SymmetrizeInPlace(Eigen::MatrixXd& s) {
  for (Index j = 0; j < s.cols(); ++j) {
    for (Index i = j; i < s.rows(); ++i) s(i, j) = s(j, i) = 0.5 * (s(i, j) + s(j, i));
  }
}

using RowMajorMap =
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

// Block i of a factor's Jacobian as Factor::Evaluate writes it: row-major,
// m x dof_i.
RowMajorMap JacobianBlock(const double* data, int m, int dof) { return RowMajorMap(data, m, dof); }

// The strictly upper triangle of a square matrix set from its lower one.
void MirrorLowerInPlace(Eigen::MatrixXd& a) {
  for (Index j = 0; j < a.cols(); ++j) {
    for (Index i = j + 1; i < a.rows(); ++i) a(j, i) = a(i, j);
  }
}

const lie::CompositeState::Block* FindBlock(const lie::CompositeState& x,
                                            const lie::BlockKey& key) {
  for (const lie::CompositeState::Block& block : x.blocks()) {
    if (block.key == key) return &block;
  }
  return nullptr;
}

}  // namespace

Ekf::Ekf(lie::CompositeState x0, Eigen::MatrixXd p0, double t0, EkfOptions options)
    : x_(std::move(x0)), p_(std::move(p0)), t_(t0), options_(std::move(options)), gate_(options_) {
  if (!std::isfinite(t0)) throw std::invalid_argument("Ekf: initial time is not finite");
  lie::RequireCovariance(p_, x_.Dim(), "Ekf", "initial covariance");
  // Predict and Update keep P exactly symmetric; start it so.
  p_ = 0.5 * (p_ + p_.transpose()).eval();
}

void CountRejection(std::map<std::string, long>& counts, const char* who, const std::string& type,
                    const std::string& reason, const std::string& detail) {
  ++counts[type + "/" + reason];
  if (reason == "gated") {
    VLOG(1) << who << ": " << type << " gated: " << detail;
  } else {
    LOG_FIRST_N(WARNING, 20) << who << ": rejected " << type << " (" << reason << "): " << detail;
  }
}

void Ekf::Count(const std::string& type, const std::string& reason, const std::string& detail) {
  CountRejection(stats_.rejected, "Ekf", type, reason, detail);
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
    const VectorMap value(lie::AmbientData(propagation.values[i]), ambient);
    if (!AllFinite(value)) {
      Count("propagation", "non_finite",
            NonFiniteDetail("new value of " + lie::ToString(key), value));
      return false;
    }
    for (int k = 0; k < block->dim; ++k) indices.push_back(block->offset + k);
  }
  switch (propagator_.Apply(propagation.jacobian, propagation.noise, indices, p_)) {
    case CovariancePropagator::Result::kApplied:
      break;
    case CovariancePropagator::Result::kMalformed:
      Count("propagation", "malformed",
            "Jacobian or noise is not " + std::to_string(indices.size()) + "x" +
                std::to_string(indices.size()));
      return false;
    case CovariancePropagator::Result::kNonFinite:
      Count("propagation", "non_finite", "Jacobian or noise");
      return false;
    case CovariancePropagator::Result::kBadNoise:
      Count("propagation", "bad_noise", "process noise is not symmetric PSD");
      return false;
  }

  for (size_t i = 0; i < propagation.keys.size(); ++i) {
    x_.SetValue(propagation.keys[i], propagation.values[i]);
  }
  t_ = std::max(t_, t);
  ++stats_.predictions;
  return true;
}

double GateThresholds::Threshold(const std::string& type, int dof) const {
  for (const Gate& gate : gates_) {
    if (gate.dof == dof && gate.type == type) return gate.threshold;
  }
  const auto it = options_.gate_probability.find(type);
  const double probability =
      it != options_.gate_probability.end() ? it->second : options_.default_gate_probability;
  const double threshold = probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                              : ChiSquareQuantile(probability, dof);
  gates_.push_back({type, dof, threshold});
  return threshold;
}

UpdateResult& Ekf::Reject(UpdateResult& result, const std::string& type, const std::string& reason,
                          const std::string& detail) {
  Count(type, reason, detail);
  result.status = reason == "gated" ? UpdateStatus::kGated : UpdateStatus::kRejected;
  result.reason = reason + ": " + detail;
  return result;
}

bool Ekf::Linearize(const factors::Factor& factor, double t, UpdateResult& result) {
  const std::string& type = factor.type();
  const auto reject = [&](const std::string& reason, const std::string& detail) {
    Reject(result, type, reason, detail);
    return false;
  };
  if (!std::isfinite(t)) return reject("non_finite_time", "measurement time is not finite");
  if (t < t_ - options_.time_tolerance_s) {
    return reject("older_than_filter", "measured at t = " + std::to_string(t) +
                                           " s, filter is at " + std::to_string(t_) + " s");
  }
  const Eigen::Map<const Eigen::VectorXd> y = factor.measurement();
  if (!AllFinite(y)) {
    return reject("non_finite_measurement", NonFiniteDetail("measurement", y));
  }

  // Gather the blocks the factor touches.
  Scratch& s = scratch_;
  const auto& specs = factor.blocks();
  s.parameters.clear();
  s.offsets.clear();
  int total_dof = 0;
  for (const factors::BlockSpec& spec : specs) {
    const lie::CompositeState::Block* block = FindBlock(x_, spec.key);
    if (block == nullptr) {
      throw std::invalid_argument("Ekf: " + type + " factor names block " +
                                  lie::ToString(spec.key) + ", which the state does not hold");
    }
    if (lie::KindOf(block->value) != spec.kind || block->dim != spec.dof) {
      throw std::invalid_argument("Ekf: " + type + " factor expects block " +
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
  if (!AllFinite(s.residual)) {
    return reject("non_finite_residual", NonFiniteDetail("residual", s.residual));
  }
  // The Jacobian's map is built twice: a named one costs each update 16
  // instructions more (callgrind).
  if (!AllFinite(VectorMap(s.jacobian.data(), m * total_dof))) {
    return reject("non_finite_jacobian",
                  NonFiniteDetail("Jacobian", VectorMap(s.jacobian.data(), m * total_dof)));
  }

  return true;
}

void Ekf::CrossCovarianceAndInnovation(const factors::Factor& factor) {
  Scratch& s = scratch_;
  const auto& specs = factor.blocks();
  const int m = factor.num_residuals();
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
    s.s.noalias() +=
        JacobianBlock(s.jacobian_ptrs[i], m, dof) * s.pht.middleRows(s.offsets[i], dof);
  }
}

void Ekf::Innovation(const factors::Factor& factor) {
  Scratch& s = scratch_;
  const auto& specs = factor.blocks();
  const int m = factor.num_residuals();
  // S = R + sum_ij H_i P_ij H_j^T over the touched blocks only: O(m d^2),
  // not the O(m n d) of P H^T, which only Update's gain needs.
  s.s = factor.noise().covariance();
  for (size_t i = 0; i < specs.size(); ++i) {
    for (size_t j = 0; j < specs.size(); ++j) {
      s.hp.noalias() = JacobianBlock(s.jacobian_ptrs[i], m, specs[i].dof) *
                       p_.block(s.offsets[i], s.offsets[j], specs[i].dof, specs[j].dof);
      s.s.noalias() += s.hp * JacobianBlock(s.jacobian_ptrs[j], m, specs[j].dof).transpose();
    }
  }
}

bool Ekf::Gate(const std::string& type, int m, UpdateResult& result) {
  Scratch& s = scratch_;
  const double threshold = gate_.Threshold(type, m);
  if (m == 1) {
    const double s00 = s.s(0, 0);
    // As the LLT of a 1x1 matrix: a NaN passes here and is gated.
    if (s00 <= 0.0) {
      Reject(result, type, "innovation_not_pd", "innovation covariance is not positive definite");
      return false;
    }
    const double r0 = s.residual(0);
    result.nis = r0 * (r0 / s00);
  } else {
    SymmetrizeInPlace(s.s);
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(s.s);
    if (llt.info() != Eigen::Success) {
      Reject(result, type, "innovation_not_pd", "innovation covariance is not positive definite");
      return false;
    }
    // w = L^-1 r0, so that the NIS is |w|^2 (and Update's delta = -C w).
    s.w = s.residual;
    s.s.triangularView<Eigen::Lower>().solveInPlace(s.w);
    result.nis = s.w.squaredNorm();
  }
  if (!(result.nis <= threshold)) {
    Reject(result, type, "gated",
           "NIS " + std::to_string(result.nis) + " > " + std::to_string(threshold));
    return false;
  }
  return true;
}

UpdateResult Ekf::Update(const factors::Factor& factor, double t) {
  UpdateResult result;
  const int m = factor.num_residuals();
  if (!Linearize(factor, t, result)) return result;
  CrossCovarianceAndInnovation(factor);
  if (!Gate(factor.type(), m, result)) return result;
  Scratch& s = scratch_;
  const int n = x_.Dim();
  // K = P H^T S^-1, delta = -K r0, P <- P - K S K^T = P - C C^T with
  // C = P H^T L^-T (S = L L^T, L in S's lower triangle after Gate), as m
  // rank-one updates: each entry is then computed once from c_i c_j =
  // c_j c_i, and P stays exactly symmetric.
  s.delta.resize(n);
  if (m == 1) {
    const double s00 = s.s(0, 0);
    s.delta.noalias() = (-s.residual(0) / s00) * s.pht.col(0);
    s.pht.col(0) /= std::sqrt(s00);
    SubtractOuterProduct(s.pht.data(), n, p_.data(), n);
  } else {
    s.s.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(s.pht);
    s.delta.noalias() = -s.pht * s.w;
    for (int l = 0; l < m; ++l) SubtractOuterProduct(s.pht.col(l).data(), n, p_.data(), n);
  }
  x_.PlusInPlace(s.delta);
  t_ = std::max(t_, t);
  ++stats_.updates_applied;
  result.status = UpdateStatus::kApplied;
  return result;
}

void Ekf::AddInformation(const factors::Factor& factor, Eigen::MatrixXd& information,
                         Eigen::VectorXd& gradient) {
  Scratch& s = scratch_;
  const auto& specs = factor.blocks();
  const int m = factor.num_residuals();
  const Eigen::Map<const Eigen::MatrixXd> whiten = factor.noise().sqrt_information();
  // The whitened residual b = W r0 and Jacobian blocks A_i = W H_i
  // (R^-1 = W^T W): the factor adds A_i^T A_j to the information's block
  // (i, j) and A_i^T b to the gradient's block i.
  s.w.noalias() = whiten * s.residual;
  s.whitened.resize(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    s.whitened[i].noalias() = whiten * JacobianBlock(s.jacobian_ptrs[i], m, specs[i].dof);
  }
  // Only the lower triangle is read (UpdateJointly): the blocks (i, j) on or
  // below the diagonal, the factor's blocks being distinct.
  for (size_t i = 0; i < specs.size(); ++i) {
    const int oi = s.offsets[i];
    gradient.segment(oi, specs[i].dof).noalias() += s.whitened[i].transpose() * s.w;
    for (size_t j = 0; j < specs.size(); ++j) {
      if (s.offsets[j] > oi) continue;
      information.block(oi, s.offsets[j], specs[i].dof, specs[j].dof).noalias() +=
          s.whitened[i].transpose() * s.whitened[j];
    }
  }
}

std::vector<UpdateResult> Ekf::UpdateJointly(const std::vector<const factors::Factor*>& factors,
                                             double t) {
  std::vector<UpdateResult> results(factors.size());
  Scratch& s = scratch_;
  const int n = x_.Dim();
  s.information.setZero(n, n);
  s.gradient.setZero(n);
  int applied = 0;
  for (size_t k = 0; k < factors.size(); ++k) {
    const factors::Factor& factor = *factors[k];
    if (!Linearize(factor, t, results[k])) continue;
    Innovation(factor);
    if (!Gate(factor.type(), factor.num_residuals(), results[k])) continue;
    AddInformation(factor, s.information, s.gradient);
    results[k].status = UpdateStatus::kApplied;
    ++applied;
  }
  if (applied == 0) return results;

  // The information form without inverting P. With P = L L^T and
  // M = I + L^T Lambda L = Lm Lm^T (eigenvalues >= 1: never singular,
  // however small P is),
  //     P+ = (P^-1 + Lambda)^-1 = L M^-1 L^T = C^T C,  C = Lm^-1 L^T,
  //     delta = -P+ g.
  // C^T C is formed in the lower triangle and mirrored: P stays exactly
  // symmetric, and positive definite by construction.
  const Eigen::LLT<Eigen::MatrixXd> p_factor(p_);
  if (p_factor.info() == Eigen::Success) {
    const auto l = p_factor.matrixL();
    s.c.noalias() = s.information.selfadjointView<Eigen::Lower>() * l.toDenseMatrix();
    s.m.noalias() = l.transpose() * s.c;  // L^T Lambda L
    s.m.diagonal().array() += 1.0;
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> m_factor(s.m);
    if (m_factor.info() == Eigen::Success) {
      s.c = l.transpose();
      m_factor.matrixL().solveInPlace(s.c);  // C = Lm^-1 L^T
      p_.setZero();
      p_.selfadjointView<Eigen::Lower>().rankUpdate(s.c.transpose());
      MirrorLowerInPlace(p_);
      s.delta.noalias() = -(p_ * s.gradient);
      x_.PlusInPlace(s.delta);
      t_ = std::max(t_, t);
      stats_.updates_applied += applied;
      return results;
    }
  }
  // P is kept positive definite, so neither factorization fails but by
  // rounding; should one, the factors that passed the gate are applied one
  // after another instead, as Update applies them (which needs neither).
  LOG_FIRST_N(WARNING, 20) << "Ekf::UpdateJointly: the covariance has no Cholesky factor at t = "
                           << t << "; updating with the " << applied << " factors in turn";
  for (size_t k = 0; k < factors.size(); ++k) {
    if (results[k].status == UpdateStatus::kApplied) results[k] = Update(*factors[k], t);
  }
  return results;
}

void Ekf::AddBlock(const lie::BlockKey& key, const lie::BlockValue& value,
                   const Eigen::MatrixXd& covariance, const Eigen::MatrixXd& cross_covariance) {
  const int d = lie::TangentDim(value);
  const std::string where = "Ekf::AddBlock " + lie::ToString(key);
  lie::RequireCovariance(covariance, d, where, "covariance");
  const int n = x_.Dim();
  Eigen::MatrixXd cross =
      cross_covariance.size() == 0 ? Eigen::MatrixXd::Zero(n, d) : cross_covariance;
  if (cross.rows() != n || cross.cols() != d || !AllFinite(cross)) {
    throw std::invalid_argument(where + ": cross-covariance must be a finite " + std::to_string(n) +
                                "x" + std::to_string(d) + " matrix");
  }
  Eigen::MatrixXd p(n + d, n + d);
  p << p_, cross, cross.transpose(), 0.5 * (covariance + covariance.transpose());
  lie::RequireCovariance(p, n + d, where, "joint covariance");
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
  lie::RequireCovariance(p, x.Dim(), "Ekf::SetBelief", "covariance");
  x_ = x;
  p_ = 0.5 * (p + p.transpose());
}

}  // namespace dclipse::filters
