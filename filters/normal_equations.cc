#include "filters/normal_equations.h"

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <amd.h>

namespace dclipse::filters {
namespace {

// A block's key, ordered by column and then row: the order of H's columns
// and of the rows within each.
uint64_t BlockKey(int row, int col) {
  return (static_cast<uint64_t>(col) << 32) | static_cast<uint32_t>(row);
}

// The variables' elimination order, as each one's place in it: approximate
// minimum degree on the symmetric graph of the pairs (row < col keys of
// variable indices).
std::vector<int> AmdPlaces(int num_variables, const std::vector<uint64_t>& pairs) {
  std::vector<int> degree(num_variables, 0);
  for (const uint64_t key : pairs) {
    ++degree[key & 0xffffffffu];
    ++degree[key >> 32];
  }
  std::vector<int> begin(num_variables + 1, 0);  // the graph, both triangles
  for (int v = 0; v < num_variables; ++v) begin[v + 1] = begin[v] + degree[v];
  std::vector<int> neighbours(begin.back());
  std::vector<int> next(begin.begin(), begin.end() - 1);
  for (const uint64_t key : pairs) {  // sorted by column, then row
    neighbours[next[key >> 32]++] = static_cast<int>(key & 0xffffffffu);
  }
  for (const uint64_t key : pairs) {
    neighbours[next[key & 0xffffffffu]++] = static_cast<int>(key >> 32);
  }
  std::vector<int> order(num_variables);  // order[k]: the k-th eliminated
  std::iota(order.begin(), order.end(), 0);
  if (!pairs.empty()) {  // without them any order is without fill (and AMD takes no empty graph)
    const int status =
        amd_order(num_variables, begin.data(), neighbours.data(), order.data(), nullptr, nullptr);
    if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED) {
      throw std::runtime_error("NormalEquations: AMD ordering failed (status " +
                               std::to_string(status) + ")");
    }
  }
  std::vector<int> place(num_variables);
  for (int k = 0; k < num_variables; ++k) place[order[k]] = k;
  return place;
}

}  // namespace

NormalEquations::NormalEquations(std::vector<int> dims, std::vector<int> term_begin,
                                 std::vector<int> term_variables)
    : dims_(std::move(dims)),
      term_begin_(std::move(term_begin)),
      term_variables_(std::move(term_variables)) {
  const int num_variables = static_cast<int>(dims_.size());
  if (term_begin_.empty() || term_begin_.front() != 0 ||
      term_begin_.back() != static_cast<int>(term_variables_.size()) ||
      !std::is_sorted(term_begin_.begin(), term_begin_.end())) {
    throw std::invalid_argument("NormalEquations: term_begin does not delimit term_variables");
  }
  // Every pair of variables a term involves together, first as variable
  // indices (for the ordering), then as places in the order.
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
            BlockKey(std::min(variables[i], variables[j]), std::max(variables[i], variables[j])));
      }
    }
  }
  std::vector<uint64_t> keys = pair_keys;
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<uint64_t> off_diagonal;
  std::copy_if(keys.begin(), keys.end(), std::back_inserter(off_diagonal),
               [](uint64_t key) { return (key >> 32) != (key & 0xffffffffu); });
  const std::vector<int> place = AmdPlaces(num_variables, off_diagonal);
  const auto placed = [&](uint64_t key) {
    const int a = place[key & 0xffffffffu];
    const int b = place[key >> 32];
    return BlockKey(std::min(a, b), std::max(a, b));
  };
  for (uint64_t& key : pair_keys) key = placed(key);
  for (uint64_t& key : keys) key = placed(key);
  std::sort(keys.begin(), keys.end());
  term_blocks_.resize(pair_keys.size());
  for (size_t k = 0; k < pair_keys.size(); ++k) {
    term_blocks_[k] =
        static_cast<int>(std::lower_bound(keys.begin(), keys.end(), pair_keys[k]) - keys.begin());
  }
  // The variables' columns in their places' order.
  std::vector<int> at_place(num_variables);
  for (int v = 0; v < num_variables; ++v) at_place[place[v]] = v;
  offsets_.resize(dims_.size());
  int dim = 0;
  for (const int v : at_place) {
    offsets_[v] = dim;
    dim += dims_[v];
  }
  // The blocks of each column variable by row, the diagonal one last (every
  // variable of a term pairs with itself).
  blocks_.reserve(keys.size());
  std::vector<int> column_rows(dims_.size(), 0);  // the rows above the diagonal block
  for (const uint64_t key : keys) {
    const int row = at_place[key & 0xffffffffu];
    const int col = at_place[key >> 32];
    blocks_.push_back({row, col, column_rows[col]});
    if (row != col) column_rows[col] += dims_[row];
  }
  Eigen::VectorXi nonzeros(dim);
  for (int v = 0; v < num_variables; ++v) {
    for (int c = 0; c < dims_[v]; ++c) nonzeros[offsets_[v] + c] = column_rows[v] + c + 1;
  }
  information_.resize(dim, dim);
  information_.reserve(nonzeros);
  for (const Block& block : blocks_) {
    const int a = block.row_variable;
    const int b = block.col_variable;
    for (int c = 0; c < dims_[b]; ++c) {
      for (int r = 0; r < (a == b ? c + 1 : dims_[a]); ++r) {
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
    const int last_row = diagonal ? c + 1 : da;
    double* column = values + outer[offsets_[block.col_variable] + c] + block.before;
    if (rows == 1) {  // a scalar measurement's: the sum's one product, to the bit
      for (int r = 0; r < last_row; ++r) column[r] += left[r] * right[c];
      continue;
    }
    for (int r = 0; r < last_row; ++r) {
      double sum = 0.0;
      for (int t = 0; t < rows; ++t) sum += left[t * da + r] * right[t * db + c];
      column[r] += sum;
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
      // Block (a, b), a's columns before b's, is J_a^T J_b.
      const bool i_is_row = offsets_[variables[i]] <= offsets_[variables[j]];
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
