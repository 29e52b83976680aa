#include "consensus/recondition.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "lie/matrix_checks.h"

namespace dclipse::consensus {

namespace {

using lie::BlockKey;
using lie::CompositeState;

[[noreturn]] void Fail(const std::string& what) {
  throw std::invalid_argument("Recondition: " + what);
}

// Shared keys unique and in `full`; fused.mean holding exactly those keys in
// that order, with the same groups and sizes as in `full`.
void CheckKeys(const CompositeState& full, const std::vector<BlockKey>& shared_keys,
               const CompositeState& fused) {
  for (size_t k = 0; k < shared_keys.size(); ++k) {
    const BlockKey& key = shared_keys[k];
    if (std::find(shared_keys.begin(), shared_keys.begin() + static_cast<long>(k), key) !=
        shared_keys.begin() + static_cast<long>(k)) {
      Fail("shared block " + lie::ToString(key) + " is listed twice");
    }
    if (!full.Contains(key))
      Fail("shared block " + lie::ToString(key) + " is not in the full state");
  }
  const std::vector<BlockKey> fused_keys = fused.Keys();
  for (size_t k = 0; k < std::max(fused_keys.size(), shared_keys.size()); ++k) {
    if (k >= shared_keys.size()) {
      Fail("the fused mean has block " + lie::ToString(fused_keys[k]) +
           ", which is not a shared block");
    }
    const BlockKey& key = shared_keys[k];
    if (k >= fused_keys.size() || fused_keys[k] != key) {
      if (fused.Contains(key)) {
        Fail("the fused mean's blocks are not in the order of the shared keys: shared block " +
             lie::ToString(key) + " is not its block " + std::to_string(k));
      }
      Fail("the fused mean has no block " + lie::ToString(key));
    }
    const CompositeState::Block& in_full = full.GetBlock(key);
    const CompositeState::Block& in_fused = fused.GetBlock(key);
    if (in_full.value.index() != in_fused.value.index() || in_full.dim != in_fused.dim) {
      Fail("shared block " + lie::ToString(key) + " is " + lie::GroupName(in_full.value) +
           " of dimension " + std::to_string(in_full.dim) + " in the full state but " +
           lie::GroupName(in_fused.value) + " of dimension " + std::to_string(in_fused.dim) +
           " in the fused mean");
    }
  }
}

// The state with `full`'s layout whose blocks are taken from `shared` or
// `unique`, whichever holds the key.
CompositeState Assemble(const CompositeState& full, const CompositeState& shared,
                        const CompositeState& unique) {
  CompositeState out;
  for (const CompositeState::Block& block : full.blocks()) {
    const CompositeState& source = shared.Contains(block.key) ? shared : unique;
    out.AddValue(block.key, source.GetBlock(block.key).value);
  }
  return out;
}

}  // namespace

filters::Belief Recondition(const filters::Belief& full,
                            const std::vector<lie::BlockKey>& shared_keys,
                            const filters::Belief& fused) {
  lie::RequireCovariance(full.covariance, full.mean.Dim(), "Recondition", "full belief covariance");
  lie::RequireCovariance(fused.covariance, fused.mean.Dim(), "Recondition",
                         "fused belief covariance");
  CheckKeys(full.mean, shared_keys, fused.mean);

  const Eigen::MatrixXd p_star = 0.5 * (fused.covariance + fused.covariance.transpose());

  std::vector<BlockKey> unique_keys;
  for (const BlockKey& key : full.mean.Keys()) {
    if (std::find(shared_keys.begin(), shared_keys.end(), key) == shared_keys.end()) {
      unique_keys.push_back(key);
    }
  }
  const std::vector<int> s = full.mean.TangentIndices(shared_keys);
  const std::vector<int> u = full.mean.TangentIndices(unique_keys);
  const Eigen::MatrixXd& p = full.covariance;

  // P_SS is a principal block of the positive definite P and P~_UU its Schur
  // complement, so both are positive definite; the test below only guards
  // the solve against rounding.
  const Eigen::MatrixXd p_ss = p(s, s);
  const Eigen::LLT<Eigen::MatrixXd> p_ss_llt(p_ss);
  if (!s.empty() && p_ss_llt.info() != Eigen::Success) {
    Fail("full belief covariance is not positive definite on the shared blocks");
  }
  filters::Belief out;
  out.covariance.resize(p.rows(), p.cols());
  if (s.empty()) {
    out.mean = full.mean;
    out.covariance = 0.5 * (p + p.transpose());
    return out;
  }
  if (u.empty()) {
    out.mean = Assemble(full.mean, fused.mean, CompositeState());
    out.covariance(s, s) = p_star;
    return out;
  }

  // The conditional p(U | S) (eq:conditional_dist).
  const Eigen::MatrixXd p_su = p(s, u);
  const Eigen::MatrixXd m = p_ss_llt.solve(p_su).transpose();  // P_US P_SS^-1
  Eigen::MatrixXd p_uu_given_s = p(u, u) - m * p_su;
  p_uu_given_s = 0.5 * (p_uu_given_s + p_uu_given_s.transpose()).eval();

  // The shift of the shared blocks and the unique blocks' new mean.
  const CompositeState x_shared = full.mean.Subset(shared_keys);
  const CompositeState x_unique = full.mean.Subset(unique_keys);
  const Eigen::VectorXd dx = fused.mean.Minus(x_shared);
  const Eigen::VectorXd m_dx = m * dx;
  const CompositeState x_unique_new = x_unique.Plus(m_dx);

  // J_S = Jr(M dx) M JrInv(dx), J_U = Jr(M dx) (eqn:approx_2_BCH).
  const Eigen::MatrixXd j_u = x_unique.Jr(m_dx);
  const Eigen::MatrixXd j_s = j_u * m * x_shared.JrInv(dx);

  const Eigen::MatrixXd cross = p_star * j_s.transpose();  // P*_S J_S^T
  Eigen::MatrixXd p_uu_new = j_s * cross + j_u * p_uu_given_s * j_u.transpose();
  p_uu_new = 0.5 * (p_uu_new + p_uu_new.transpose()).eval();

  out.mean = Assemble(full.mean, fused.mean, x_unique_new);
  out.covariance(s, s) = p_star;
  out.covariance(s, u) = cross;
  out.covariance(u, s) = cross.transpose();
  out.covariance(u, u) = p_uu_new;
  return out;
}

}  // namespace dclipse::consensus
