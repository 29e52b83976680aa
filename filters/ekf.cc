#include "filters/ekf.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <variant>

#include <glog/logging.h>

#include <Eigen/Cholesky>

#include "filters/chi_square.h"

namespace dclipse::filters {

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

bool IsSymmetric(const Eigen::MatrixXd& p) {
  const double scale = std::max(1e-300, p.cwiseAbs().maxCoeff());
  return (p - p.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale;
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
  std::vector<int> indices;
  for (size_t i = 0; i < propagation.keys.size(); ++i) {
    const lie::BlockKey& key = propagation.keys[i];
    if (!x_.Contains(key)) {
      Count("propagation", "unknown_block", lie::ToString(key));
      return false;
    }
    const auto& block = x_.GetBlock(key);
    if (block.value.index() != propagation.values[i].index() ||
        lie::TangentDim(propagation.values[i]) != block.dim) {
      Count("propagation", "malformed", "block " + lie::ToString(key) + " changes group or size");
      return false;
    }
    const int ambient = lie::AmbientSize(propagation.values[i]);
    const double* data = lie::AmbientData(propagation.values[i]);
    if (!Eigen::Map<const Eigen::VectorXd>(data, ambient).allFinite()) {
      Count("propagation", "non_finite", "new value of " + lie::ToString(key));
      return false;
    }
    for (int k = 0; k < block.dim; ++k) indices.push_back(block.offset + k);
  }
  const int d = static_cast<int>(indices.size());
  const Eigen::MatrixXd& a = propagation.jacobian;
  const Eigen::MatrixXd& q = propagation.noise;
  if (a.rows() != d || a.cols() != d || q.rows() != d || q.cols() != d) {
    Count("propagation", "malformed",
          "Jacobian or noise is not " + std::to_string(d) + "x" + std::to_string(d));
    return false;
  }
  if (!a.allFinite() || !q.allFinite()) {
    Count("propagation", "non_finite", "Jacobian or noise");
    return false;
  }
  if (!IsSymmetric(q) || (d > 0 && q.diagonal().minCoeff() < 0.0)) {
    Count("propagation", "bad_noise", "process noise is not symmetric PSD");
    return false;
  }

  // P <- F P F^T + Q with F = I outside the propagated blocks:
  // rows then columns of the propagated indices, then the noise. A
  // contiguous range (one robot's blocks, or the whole state) avoids the
  // gathers of indexed views.
  const bool contiguous = d > 0 && indices.back() - indices.front() == d - 1;
  if (contiguous) {
    const int o = indices.front();
    const Eigen::MatrixXd rows = a * p_.middleRows(o, d);
    p_.middleRows(o, d) = rows;
    const Eigen::MatrixXd cols = p_.middleCols(o, d) * a.transpose();
    p_.middleCols(o, d) = cols;
    p_.block(o, o, d, d) += q;
  } else {
    const Eigen::MatrixXd rows = a * p_(indices, Eigen::all);
    p_(indices, Eigen::all) = rows;
    const Eigen::MatrixXd cols = p_(Eigen::all, indices) * a.transpose();
    p_(Eigen::all, indices) = cols;
    p_(indices, indices) += q;
  }
  p_ = 0.5 * (p_ + p_.transpose()).eval();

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
  if (!y.allFinite()) return reject("non_finite_measurement", "measurement is not finite");

  // Gather the blocks the factor touches.
  const auto& specs = factor.blocks();
  std::vector<const double*> parameters;
  std::vector<int> offsets;
  for (const factors::BlockSpec& spec : specs) {
    if (!x_.Contains(spec.key)) {
      throw std::invalid_argument("Ekf::Update: " + type + " factor names block " +
                                  lie::ToString(spec.key) + ", which the state does not hold");
    }
    const auto& block = x_.GetBlock(spec.key);
    if (lie::KindOf(block.value) != spec.kind || block.dim != spec.dof) {
      throw std::invalid_argument("Ekf::Update: " + type + " factor expects block " +
                                  lie::ToString(spec.key) + " of another group or size");
    }
    parameters.push_back(lie::AmbientData(block.value));
    offsets.push_back(block.offset);
  }
  const int m = factor.num_residuals();
  Eigen::VectorXd r0(m);
  std::vector<RowMajorMatrix> h(specs.size());
  std::vector<double*> h_ptrs(specs.size());
  for (size_t i = 0; i < specs.size(); ++i) {
    h[i].resize(m, specs[i].dof);
    h_ptrs[i] = h[i].data();
  }
  if (!factor.Evaluate(parameters.data(), r0.data(), h_ptrs.data())) {
    return reject("evaluation_failed", "the residual is undefined at the estimate");
  }
  if (!r0.allFinite()) return reject("non_finite_residual", "residual is not finite");
  for (const RowMajorMatrix& hi : h) {
    if (!hi.allFinite()) return reject("non_finite_jacobian", "Jacobian is not finite");
  }

  // P H^T from the touched columns only, then S = H P H^T + R.
  const int n = x_.Dim();
  Eigen::MatrixXd pht = Eigen::MatrixXd::Zero(n, m);
  for (size_t i = 0; i < specs.size(); ++i) {
    pht.noalias() += p_.middleCols(offsets[i], specs[i].dof) * h[i].transpose();
  }
  Eigen::MatrixXd s = factor.noise().covariance();
  for (size_t i = 0; i < specs.size(); ++i) {
    s.noalias() += h[i] * pht.middleRows(offsets[i], specs[i].dof);
  }
  s = 0.5 * (s + s.transpose()).eval();
  const Eigen::LLT<Eigen::MatrixXd> llt(s);
  if (llt.info() != Eigen::Success) {
    return reject("innovation_not_pd", "innovation covariance is not positive definite");
  }
  result.nis = r0.dot(llt.solve(r0));
  const double threshold = GateThreshold(type, m);
  if (!(result.nis <= threshold)) {
    return reject("gated", "NIS " + std::to_string(result.nis) + " > " + std::to_string(threshold));
  }

  // K = P H^T S^-1; delta = -K r0; P <- P - K (P H^T)^T.
  const Eigen::MatrixXd k = llt.solve(pht.transpose()).transpose();
  const Eigen::VectorXd delta = -k * r0;
  p_.noalias() -= k * pht.transpose();
  p_ = 0.5 * (p_ + p_.transpose()).eval();
  x_.PlusInPlace(delta);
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
  p << p_, cross, cross.transpose(), covariance;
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
