#include "filters/normal_equations.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace dclipse::filters {
namespace {

// A block's key, ordered by column variable and then row variable: the
// order of H's columns and of the rows within each.
uint64_t BlockKey(int row_variable, int col_variable) {
  return (static_cast<uint64_t>(col_variable) << 32) | static_cast<uint32_t>(row_variable);
}

}  // namespace

NormalEquations::NormalEquations(std::vector<int> dims, std::vector<int> term_begin,
                                 std::vector<int> term_variables)
    : dims_(std::move(dims)),
      term_begin_(std::move(term_begin)),
      term_variables_(std::move(term_variables)) {
  const int num_variables = static_cast<int>(dims_.size());
  offsets_.resize(dims_.size());
  int dim = 0;
  for (int v = 0; v < num_variables; ++v) {
    offsets_[v] = dim;
    dim += dims_[v];
  }
  if (term_begin_.empty() || term_begin_.front() != 0 ||
      term_begin_.back() != static_cast<int>(term_variables_.size()) ||
      !std::is_sorted(term_begin_.begin(), term_begin_.end())) {
    throw std::invalid_argument("NormalEquations: term_begin does not delimit term_variables");
  }
  // Every pair of variables a term involves together, as a block key.
  const int num_terms = static_cast<int>(term_begin_.size()) - 1;
  std::vector<uint64_t> pair_keys;
  term_first_.resize(num_terms);
  for (int f = 0; f < num_terms; ++f) {
    const int* variables = term_variables_.data() + term_begin_[f];
    const int count = term_begin_[f + 1] - term_begin_[f];
    if (f > 0 && count == term_begin_[f] - term_begin_[f - 1] &&
        std::equal(variables, variables + count, variables - count)) {
      term_first_[f] = term_first_[f - 1];  // its pairs are the last term's
      continue;
    }
    term_first_[f] = static_cast<int>(pair_keys.size());
    for (int i = 0; i < count; ++i) {
      if (variables[i] < 0 || variables[i] >= num_variables ||
          std::find(variables, variables + i, variables[i]) != variables + i) {
        throw std::invalid_argument("NormalEquations: term " + std::to_string(f) +
                                    " names variable " + std::to_string(variables[i]) +
                                    " out of range or twice");
      }
      for (int j = 0; j <= i; ++j) {
        pair_keys.push_back(
            BlockKey(std::max(variables[i], variables[j]), std::min(variables[i], variables[j])));
      }
    }
  }
  std::vector<uint64_t> keys = pair_keys;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  term_blocks_.resize(pair_keys.size());
  for (size_t k = 0; k < pair_keys.size(); ++k) {
    term_blocks_[k] =
        static_cast<int>(std::lower_bound(keys.begin(), keys.end(), pair_keys[k]) - keys.begin());
  }
  // The blocks of each column variable, the diagonal one first (every
  // variable of a term pairs with itself), then by row.
  blocks_.reserve(keys.size());
  std::vector<int> column_rows(dims_.size(), 0);  // the off-diagonal rows of each column
  for (const uint64_t key : keys) {
    const int row = static_cast<int>(key & 0xffffffffu);
    const int col = static_cast<int>(key >> 32);
    blocks_.push_back({row, col, row == col ? 0 : column_rows[col]});
    if (row != col) column_rows[col] += dims_[row];
  }
  Eigen::VectorXi nonzeros(dim);
  for (int v = 0; v < num_variables; ++v) {
    for (int c = 0; c < dims_[v]; ++c) nonzeros[offsets_[v] + c] = dims_[v] - c + column_rows[v];
  }
  information_.resize(dim, dim);
  information_.reserve(nonzeros);
  for (const Block& block : blocks_) {
    const int a = block.row_variable;
    const int b = block.col_variable;
    for (int c = 0; c < dims_[b]; ++c) {
      for (int r = a == b ? c : 0; r < dims_[a]; ++r) {
        information_.insert(offsets_[a] + r, offsets_[b] + c) = 0.0;
      }
    }
  }
  information_.makeCompressed();
  gradient_ = Eigen::VectorXd::Zero(dim);
  ldlt_.analyzePattern(information_);
}

NormalEquations::~NormalEquations() = default;

void NormalEquations::SetZero() {
  factorized_ = false;
  std::fill_n(information_.valuePtr(), information_.nonZeros(), 0.0);
  gradient_.setZero();
  squared_norm_ = 0.0;
}

void NormalEquations::AddProduct(const Block& block, int rows, const double* left,
                                 const double* right) {
  const int da = dims_[block.row_variable];
  const int db = dims_[block.col_variable];
  const bool diagonal = block.row_variable == block.col_variable;
  const int* outer = information_.outerIndexPtr();
  double* values = information_.valuePtr();
  for (int c = 0; c < db; ++c) {
    const int first_row = diagonal ? c : 0;
    double* column =
        values + outer[offsets_[block.col_variable] + c] + (diagonal ? 0 : db - c + block.before);
    if (rows == 1) {  // a scalar measurement's: the sum's one product, to the bit
      for (int r = first_row; r < da; ++r) column[r - first_row] += left[r] * right[c];
      continue;
    }
    for (int r = first_row; r < da; ++r) {
      double sum = 0.0;
      for (int t = 0; t < rows; ++t) sum += left[t * da + r] * right[t * db + c];
      column[r - first_row] += sum;
    }
  }
}

void NormalEquations::Add(int term, int rows, const double* residual,
                          const double* const* jacobians) {
  factorized_ = false;
  const int* variables = term_variables_.data() + term_begin_[term];
  const int count = term_begin_[term + 1] - term_begin_[term];
  const int* blocks = term_blocks_.data() + term_first_[term];
  for (int t = 0; t < rows; ++t) squared_norm_ += residual[t] * residual[t];
  for (int i = 0; i < count; ++i) {
    const int di = dims_[variables[i]];
    double* g = gradient_.data() + offsets_[variables[i]];
    for (int c = 0; c < di; ++c) {
      double sum = 0.0;
      for (int t = 0; t < rows; ++t) sum += jacobians[i][t * di + c] * residual[t];
      g[c] += sum;
    }
    for (int j = 0; j <= i; ++j) {
      // Block (a, b), a >= b, is J_a^T J_b.
      const bool i_is_row = variables[i] >= variables[j];
      AddProduct(blocks_[blocks[i * (i + 1) / 2 + j]], rows, jacobians[i_is_row ? i : j],
                 jacobians[i_is_row ? j : i]);
    }
  }
}

const SparseLdlt* NormalEquations::Factorize(double min_pivot_ratio) {
  ldlt_.factorize(information_);
  factorized_ =
      ldlt_.info() == Eigen::Success && PassesPivotTest(ldlt_, information_, min_pivot_ratio);
  return CurrentFactorization();
}

std::optional<Eigen::VectorXd> NormalEquations::Step(double min_pivot_ratio) {
  const SparseLdlt* ldlt = Factorize(min_pivot_ratio);
  if (ldlt == nullptr) return std::nullopt;
  return Eigen::VectorXd(-ldlt->solve(gradient_));
}

}  // namespace dclipse::filters
