// A factor: a residual r(X_1, .., X_k) over k state blocks, with the analytic
// Jacobian of r with respect to a right perturbation of each block, and its
// noise model R. At the true state r ~ N(0, R) (to first order).
//
// Each residual is written once, here, and serves three consumers:
//   - the EKF update (filters/ekf.h) linearizes r at the estimate,
//   - the batch estimator (filters/batch.h) and
//   - the consensus fusion (consensus/) hand it to Ceres through the
//     factor graph (filters/factor_graph.h) and FactorCostFunction
//     (factors/ceres_cost.h), which whitens it.
//
// Conventions: a measurement factor's residual is prediction minus
// measurement, r = h(X) - y; a group-valued factor's is r = Y^-1 X in the
// tangent, e.g. Prior: r = X (-) X_bar.
//
// Keys: blocks()[i].key names the state block that parameters[i] holds, in
// every consumer (the EKF finds the block in its state, the factor graph
// binds the variable), as GTSAM's NonlinearFactor::keys(). Rekeyed places a
// copy of a factor over other blocks of the same groups, e.g. a measurement
// built for the current state (step 0) at key frame k of a batch problem.
// A factor's keys are distinct.
#ifndef DCLIPSE_FACTORS_FACTOR_H_
#define DCLIPSE_FACTORS_FACTOR_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "factors/noise_model.h"
#include "lie/composite.h"
#include "lie/inline_vector.h"

namespace dclipse::factors {

// One block a factor touches: which state block, of which group, and the
// sizes of its ambient storage and tangent space.
struct BlockSpec {
  lie::BlockKey key;
  lie::GroupKind kind;
  int ambient_size;
  int dof;

  template <class G>
  static BlockSpec Of(const lie::BlockKey& key) {
    static_assert(G::kDof != Eigen::Dynamic, "use BlockSpec::Euclidean for vector blocks");
    constexpr int ambient = G::kIsVectorSpace ? G::kDof : G::kMatrixSize * G::kMatrixSize;
    return {key, lie::KindOf<G>(), ambient, G::kDof};
  }
  static BlockSpec Euclidean(const lie::BlockKey& key, int dim) {
    return {key, lie::GroupKind::kEuclidean, dim, dim};
  }
};

// A factor's blocks, in parameter order: inline for up to two (every
// measurement factor but a prior over a whole state), so that building one
// allocates nothing for them.
using BlockSpecs = lie::InlineVector<BlockSpec, 2>;

class Factor {
 public:
  Factor(BlockSpecs blocks, NoiseModel noise)
      : blocks_(std::move(blocks)), noise_(std::move(noise)) {}
  virtual ~Factor() = default;

  const BlockSpecs& blocks() const { return blocks_; }
  int num_residuals() const { return noise_.dim(); }
  const NoiseModel& noise() const { return noise_; }

  // A short name of the factor type ("range_to_anchor", ...): gating
  // thresholds and rejection counters are kept per type. The same string of
  // static storage for every factor of a class (CopyableFactor's, from
  // Derived::kType), so that reading it does not allocate.
  virtual const std::string& type() const = 0;

  // parameters[i] holds block i in its ambient storage (lie/ceres_manifold.h;
  // for a CompositeState block, lie::AmbientData(value)). Writes the
  // unwhitened residual and, for each i with jacobians[i] != nullptr, the
  // row-major num_residuals x dof_i Jacobian w.r.t. the right perturbation
  // of block i. `jacobians` itself may be null. Returns false when the
  // residual is undefined there (e.g. a range between coincident tags).
  virtual bool Evaluate(double const* const* parameters, double* residual,
                        double** jacobians) const = 0;

  // The measured value, for factors that have one (empty otherwise); used in
  // logs and by the bad-input checks. A view of the factor's own storage
  // (reading it does not allocate), valid while the factor lives unchanged.
  virtual Eigen::Map<const Eigen::VectorXd> measurement() const {
    return Eigen::Map<const Eigen::VectorXd>(nullptr, 0);
  }

  // A copy of this factor over the blocks `keys` (one per block, in block
  // order; GTSAM's rekey): the same residual, Jacobians and noise model. The
  // new blocks must be of the same groups and sizes, which the consumer
  // checks when it binds them. Throws std::invalid_argument, naming the
  // factor type, if the number of keys differs from the number of blocks or
  // a key repeats.
  std::unique_ptr<Factor> Rekeyed(std::vector<lie::BlockKey> keys) const;
  // Rekeyed to the same robots' and parts' blocks at `step` (a key frame).
  std::unique_ptr<Factor> AtStep(int step) const;

 protected:
  // For the concrete classes' copies and assignments (CopyableFactor's Copy,
  // a factor built anew in a reused one's storage), never through the base.
  Factor(const Factor&) = default;
  Factor& operator=(const Factor&) = default;
  Factor(Factor&&) = default;
  Factor& operator=(Factor&&) = default;

 private:
  // A copy of the concrete factor; CopyableFactor writes it once for all.
  virtual std::unique_ptr<Factor> Copy() const = 0;
  // Rekeyed's checks and copy, with block i's new key new_key(i, old key).
  template <class NewKey>
  std::unique_ptr<Factor> RekeyedBy(const NewKey& new_key) const;

  BlockSpecs blocks_;
  NoiseModel noise_;
};

// The base of a concrete factor class Derived (CRTP): what Factor needs of
// every concrete class, written once: its type name, from Derived's
// `static constexpr char kType[]`, and its copy (for Factor::Rekeyed; Derived
// must be copy-constructible).
template <class Derived>
class CopyableFactor : public Factor {
 public:
  using Factor::Factor;

  const std::string& type() const final {
    static const std::string name(Derived::kType);
    return name;
  }

 private:
  std::unique_ptr<Factor> Copy() const final {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
};

// A factor's whitened linearization at `parameters` (laid out as for
// Evaluate): S r and, for each block i, S dr/dxi_i (num_residuals x dof_i),
// with S the noise model's square-root information. What a Gauss-Newton
// step needs of a factor: the factor graph's J (filters/factor_graph.h) and
// the consensus fusion's direct solve (consensus/fusion.h). Empty if the
// factor's Evaluate returns false there.
struct WhitenedLinearization {
  Eigen::VectorXd residual;
  std::vector<Eigen::MatrixXd> jacobians;
};
std::optional<WhitenedLinearization> LinearizeWhitened(const Factor& factor,
                                                       double const* const* parameters);

}  // namespace dclipse::factors

#endif  // DCLIPSE_FACTORS_FACTOR_H_
