// The on-manifold EKF over a composite state (lie/composite.h) with a
// tangent-space covariance at the mean, right perturbation:
//     X = X_hat (+) delta,  delta ~ N(0, P).
//
// Predict applies a Propagation (filters/propagation.h) to the blocks it
// names; every other block is left as it is (identity dynamics, no noise).
// Update linearizes any factors::Factor at the estimate,
//     r(X_hat (+) delta) ~ r0 + H delta,  r ~ N(0, R) at the truth,
// touching only the covariance columns of the blocks the factor involves:
// a scalar update on an n-dimensional state costs O(n^2), not O(n^3).
// The state is then corrected by delta = -K r0 with K = P H^T S^-1,
// S = H P H^T + R, and P <- P - K S K^T.
//
// The covariance is kept exactly symmetric: every step computes one value
// per pair (i, j) and stores it at both places, so no symmetrization pass
// is needed. Predict's covariance step is filters/covariance_propagation.h
// (A's identity rows, e.g. IMU biases, and zero blocks are left out of the
// products); Update's P <- P - C C^T
// (C = P H^T L^-T, S = L L^T) is m rank-one updates. Neither allocates in
// the steady state: their products and the innovation live in scratch
// buffers, which reallocate only when the sizes change between calls, the
// factor's type and measurement are read in place (Factor::type() and
// measurement() are references and views), and the gate threshold is cached
// per factor type and size on first use. Only a rejection allocates (its
// counter, log and reason).
//
// Every update is gated on the normalized innovation squared r0^T S^-1 r0
// against the chi-square quantile of the factor type's probability (default
// 0.99). Bad input is never applied: non-finite residuals, Jacobians or
// propagations, non-positive-definite innovation covariances, and
// measurements older than the filter time are rejected, counted per factor
// type and reason, and logged.
#ifndef DCLIPSE_FILTERS_EKF_H_
#define DCLIPSE_FILTERS_EKF_H_

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "factors/factor.h"
#include "filters/covariance_propagation.h"
#include "filters/propagation.h"
#include "lie/composite.h"

namespace dclipse::filters {

struct EkfOptions {
  // Gate probability per factor type (Factor::type()); types not listed use
  // `default_gate_probability`. A probability >= 1 disables the gate.
  double default_gate_probability = 0.99;
  std::map<std::string, double> gate_probability;
  // Measurements up to this much older than the filter time are accepted
  // (timestamps from different clocks round differently).
  double time_tolerance_s = 1e-9;
};

// The NIS gate of updates: for a factor type's updates with `dof`
// residuals, the chi-square quantile of the type's gate probability
// (EkfOptions; infinity if the gate is off), cached on first use. The
// EKF's, and every estimator's that gates as it does.
class GateThresholds {
 public:
  explicit GateThresholds(const EkfOptions& options) : options_(options) {}
  double Threshold(const std::string& type, int dof) const;

 private:
  struct Gate {
    std::string type;
    int dof;
    double threshold;
  };
  EkfOptions options_;
  mutable std::vector<Gate> gates_;  // few: one per factor type and size
};

// Counts a refused step or update as "type/reason" in `counts` and logs it
// (a gated update at VLOG(1), a rejection as a warning), naming `who`: the
// EKF's bookkeeping, and every estimator's that counts as it does.
void CountRejection(std::map<std::string, long>& counts, const char* who, const std::string& type,
                    const std::string& reason, const std::string& detail);

// What happened to one update.
enum class UpdateStatus { kApplied, kGated, kRejected };

struct UpdateResult {
  UpdateStatus status = UpdateStatus::kRejected;
  double nis = 0.0;    // normalized innovation squared, when computed
  std::string reason;  // why it was gated or rejected
};

// Counters, keyed "type/reason" for rejections and gating (e.g.
// "range_to_anchor/gated", "inter_robot_range/older_than_filter").
struct EkfStats {
  long predictions = 0;
  long updates_applied = 0;
  std::map<std::string, long> rejected;
};

// A marginal of the joint belief: the blocks' means and their covariance
// (with cross-covariances between them), in the order requested.
struct Belief {
  lie::CompositeState mean;
  Eigen::MatrixXd covariance;
};

class Ekf {
 public:
  // Throws std::invalid_argument if the covariance does not match the state,
  // is not finite, symmetric and positive definite (lie::RequireCovariance),
  // or t0 is not finite. The covariance is stored symmetrized, (P + P^T) / 2.
  Ekf(lie::CompositeState x0, Eigen::MatrixXd p0, double t0, EkfOptions options = {});

  const lie::CompositeState& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return p_; }
  double time() const { return t_; }
  const EkfStats& stats() const { return stats_; }
  const EkfOptions& options() const { return options_; }

  // Applies the propagation and sets the filter time to t (t >= time()).
  // Returns false (counted as "propagation/<reason>") and changes nothing if
  // the propagation is malformed (including a block named twice) or
  // non-finite, or t is older than time().
  bool Predict(const Propagation& propagation, double t);

  // Updates with a factor whose measurement was taken at time t, which must
  // not be older than time() (more than time_tolerance_s). Throws
  // std::invalid_argument if the factor names a block the state lacks.
  UpdateResult Update(const factors::Factor& factor, double t);

  // Updates with several factors measured at one time t as one joint
  // update: every factor is linearized at the current estimate and gated
  // on its own NIS against the current covariance (what Update would do
  // were it first), and the ones that pass update the state at once in the
  // information form,
  //     P+ = (P^-1 + sum_i H_i^T R_i^-1 H_i)^-1,
  //     delta = -P+ sum_i H_i^T R_i^-1 r0_i,
  // computed without inverting P (see ekf.cc). Where the measurements are
  // linear in the tangent space and no gate decision differs (Update in turn
  // gates each on the belief the previous ones left), this equals Update
  // applied to each in turn to rounding; otherwise it differs at second
  // order, since Update relinearizes after each. It costs O(n^3) whatever the number of
  // factors, against O(m n^2) for m scalar Updates in turn: the choice for
  // many measurements of one instant on a large state (a team's all-pairs
  // ranging epoch). Returns each factor's result in order; rejections and
  // gating are counted as Update counts them, and a factor that names a
  // block the state lacks throws std::invalid_argument, as in Update (the
  // factors before it are counted, and nothing is applied). Unlike Update it
  // allocates: its results, and n x n matrices for its factorizations.
  std::vector<UpdateResult> UpdateJointly(const std::vector<const factors::Factor*>& factors,
                                          double t);

  // Adds a block with its marginal covariance and its cross-covariance with
  // the existing state (n x d, zero if empty). Throws std::invalid_argument
  // unless the block's and the joint covariance are covariances
  // (lie::RequireCovariance) and the cross-covariance is finite. The joint
  // covariance is stored symmetrized.
  void AddBlock(const lie::BlockKey& key, const lie::BlockValue& value,
                const Eigen::MatrixXd& covariance,
                const Eigen::MatrixXd& cross_covariance = Eigen::MatrixXd());
  void RemoveBlock(const lie::BlockKey& key);

  // The marginal belief over the given blocks.
  Belief Marginal(const std::vector<lie::BlockKey>& keys) const;

  // Replaces the whole belief (e.g. after consensus). The state must have the
  // same layout; throws std::invalid_argument otherwise, or if the covariance
  // is not symmetric positive definite (lie::RequireCovariance).
  void SetBelief(const lie::CompositeState& x, const Eigen::MatrixXd& p);

 private:
  // Buffers reused by Predict and Update so that their products do not
  // allocate. They carry no state between calls: a copied or moved filter
  // starts with empty ones rather than duplicating them.
  struct Scratch {
    Scratch() = default;
    Scratch(const Scratch&) {}
    Scratch& operator=(const Scratch&) { return *this; }

    // Predict: tangent indices of the propagated blocks.
    std::vector<int> indices;
    // Update: the factor's inputs and outputs, H P^T and the innovation.
    std::vector<const double*> parameters;
    std::vector<int> offsets;
    std::vector<double> jacobian;
    std::vector<double*> jacobian_ptrs;
    Eigen::VectorXd residual;
    Eigen::MatrixXd pht;
    Eigen::MatrixXd s;
    Eigen::VectorXd w;  // the whitened innovation L^-1 r0, for m > 1
    Eigen::VectorXd delta;
    // Operands of the small matrix products: column offsets.
    std::vector<Eigen::Index> x_offsets;
    std::vector<Eigen::Index> w_offsets;
    // UpdateJointly: the information and gradient of the factors that
    // passed, the whitened Jacobian blocks, and n x n products.
    Eigen::MatrixXd information;
    Eigen::VectorXd gradient;
    std::vector<Eigen::MatrixXd> whitened;
    Eigen::MatrixXd hp;  // H_i P_ij, for S
    Eigen::MatrixXd c;
    Eigen::MatrixXd m;
  };

  // Update's steps, shared by UpdateJointly. Linearize checks the factor
  // and its time and writes r0 and H (by block) into the scratch; then
  // CrossCovarianceAndInnovation writes P H^T and S = H P H^T + R (Update, whose
  // gain needs P H^T), or Innovation S alone from P's touched blocks
  // (UpdateJointly); Gate computes the NIS from r0 and S (factorizing S in
  // place when m > 1: L in its lower triangle, L^-1 r0 in w) and gates.
  // Linearize and Gate return false with the result rejected, and counted,
  // otherwise.
  bool Linearize(const factors::Factor& factor, double t, UpdateResult& result);
  void CrossCovarianceAndInnovation(const factors::Factor& factor);
  void Innovation(const factors::Factor& factor);
  bool Gate(const std::string& type, int m, UpdateResult& result);
  // Adds a linearized factor's H^T R^-1 H and H^T R^-1 r0 (scratch, from
  // Linearize) to the blocks it touches.
  void AddInformation(const factors::Factor& factor, Eigen::MatrixXd& information,
                      Eigen::VectorXd& gradient);
  UpdateResult& Reject(UpdateResult& result, const std::string& type, const std::string& reason,
                       const std::string& detail);

  void Count(const std::string& type, const std::string& reason, const std::string& detail);

  lie::CompositeState x_;
  Eigen::MatrixXd p_;
  double t_;
  EkfOptions options_;
  EkfStats stats_;
  GateThresholds gate_;
  Scratch scratch_;
  CovariancePropagator propagator_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_EKF_H_
