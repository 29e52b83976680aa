// The covariance step of a prediction over some tangent indices I of an
// n-dimensional state (d = |I|, in the order of A and Q):
//
//     P <- F P F^T + Q_I,   F = I_n except F(I, I) = A,   Q_I = Q on (I, I).
//
// Ekf::Predict applies it with a Propagation's A and Q on the propagated
// blocks' indices, and the preintegrators (UnicyclePreintegrator,
// ImuPreintegrator) with their model's A and Q on the whole RMI covariance:
// one implementation of the step.
//
// A's identity rows (tangent entries the step carries unchanged, e.g. IMU
// biases) are left out of the products, and A's zero blocks are skipped. P
// stays exactly symmetric: every value of a pair (i, j) is computed once and
// stored at both places, and a Q that is symmetric only to rounding is
// symmetrized first. The scratch buffers are reused; they reallocate only
// when the sizes change from one call to the next.
#ifndef DCLIPSE_FILTERS_COVARIANCE_PROPAGATION_H_
#define DCLIPSE_FILTERS_COVARIANCE_PROPAGATION_H_

#include <vector>

#include <Eigen/Core>

namespace dclipse::filters {

class CovariancePropagator {
 public:
  enum class Result {
    kApplied,
    kMalformed,  // A or Q is not d x d
    kNonFinite,  // A or Q has a non-finite entry, or the products overflow
    kBadNoise,   // Q is not symmetric (lie/matrix_checks.h's tolerance) or has a
                 // diagonal entry < 0
  };

  // P must be square and stored contiguously (outer stride = rows), and the
  // indices distinct and in [0, n); throws std::invalid_argument otherwise.
  // P must also be exactly symmetric (unchecked: the result is symmetric
  // only then). Unless the result is kApplied, P is left unchanged.
  Result Apply(const Eigen::MatrixXd& a, const Eigen::MatrixXd& q, const std::vector<int>& indices,
               Eigen::Ref<Eigen::MatrixXd> p);

 private:
  // Buffers reused from call to call; they carry no state between calls, so
  // a copy starts with empty ones.
  struct Scratch {
    Scratch() = default;
    Scratch(const Scratch&) {}
    Scratch& operator=(const Scratch&) { return *this; }

    std::vector<int> moved;          // rows of A that are not the identity's
    std::vector<int> moved_indices;  // their state indices
    std::vector<double> row_sums;
    Eigen::MatrixXd a_moved;  // those rows of A, when they are not consecutive
    Eigen::MatrixXd pat;      // P(:, I) A_moved^T
    Eigen::MatrixXd apat;     // A_moved P(I, I) A_moved^T
    Eigen::MatrixXd q;        // (Q + Q^T) / 2, when Q is not exactly symmetric
    std::vector<Eigen::Index> x_offsets;
    std::vector<Eigen::Index> w_offsets;
  };

  // The products with A's changed rows, into scratch; then one of two ways
  // of writing P' from them (and the noise to add).
  void Multiply(const Eigen::MatrixXd& a, const std::vector<int>& indices, const double* p,
                Eigen::Index n);
  void WriteContiguous(const Eigen::MatrixXd& q, const std::vector<int>& indices, double* p,
                       Eigen::Index n);
  void WriteScattered(const Eigen::MatrixXd& q, const std::vector<int>& indices, double* p,
                      Eigen::Index n);

  Scratch scratch_;
};

}  // namespace dclipse::filters

#endif  // DCLIPSE_FILTERS_COVARIANCE_PROPAGATION_H_
