#include "filters/factor_graph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

#include <ceres/solver.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>

#include "factors/ceres_cost.h"
#include "factors/prior.h"
#include "filters/normal_equations.h"
#include "filters/selected_inversion.h"
#include "lie/ceres_manifold.h"
#include "lie/matrix_checks.h"

namespace dclipse::filters {
namespace {

ceres::Solver::Options SolverOptions(const SolveOptions& options) {
  ceres::Solver::Options solver;
  if (options.linear_algebra == LinearAlgebra::kSparse) {
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else {
    solver.linear_solver_type = ceres::DENSE_QR;
  }
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = options.num_threads;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.logging_type = ceres::SILENT;
  solver.initial_trust_region_radius = 1e12;  // Gauss-Newton steps from the start
  return solver;
}

// J^T J must be at least this well conditioned for its inverse to be a
// covariance, sparse: every pivot scaled by its diagonal entry
// (filters/selected_inversion.h); dense: kMinReciprocalCondition.
constexpr double kMinPivotRatio = 1e-12;

// Gauss-Newton halves a step that raises the cost at most this many times.
constexpr int kMaxHalvings = 30;

// Each set's joint covariance, its variables' blocks stacked in order, from
// block_of(a, b, rows, cols): the covariance block of variables a and b.
template <class Variable, class BlockOf>
std::vector<Eigen::MatrixXd> Assemble(const std::vector<std::vector<const Variable*>>& sets,
                                      const BlockOf& block_of) {
  std::vector<Eigen::MatrixXd> out;
  out.reserve(sets.size());
  for (const std::vector<const Variable*>& variables : sets) {
    std::vector<int> dims, offsets;
    int dim = 0;
    for (const Variable* variable : variables) {
      offsets.push_back(dim);
      dims.push_back(lie::TangentDim(variable->value));
      dim += dims.back();
    }
    Eigen::MatrixXd& joint = out.emplace_back(dim, dim);
    for (size_t i = 0; i < variables.size(); ++i) {
      for (size_t j = 0; j < variables.size(); ++j) {
        joint.block(offsets[i], offsets[j], dims[i], dims[j]) =
            block_of(variables[i], variables[j], dims[i], dims[j]);
      }
    }
  }
  return out;
}

// X (-) Y for two values of one group.
Eigen::VectorXd MinusValue(const lie::BlockValue& x, const lie::BlockValue& y) {
  lie::CompositeState a, b;
  a.AddValue({}, x);
  b.AddValue({}, y);
  return a.Minus(b);
}

// Appends `block` at (row, col) to a sparse matrix's triplets.
void AddBlock(const Eigen::MatrixXd& block, int row, int col,
              std::vector<Eigen::Triplet<double>>& triplets) {
  for (int c = 0; c < block.cols(); ++c) {
    for (int r = 0; r < block.rows(); ++r) triplets.emplace_back(row + r, col + c, block(r, c));
  }
}

// Whether a linearization point has a value for every one of a factor's
// variables: such a factor is linearized there (Marginalize's convention).
template <class Variables>
bool HasEvery(const FactorGraph::Values* point, const Variables& variables) {
  return point != nullptr && std::all_of(variables.begin(), variables.end(),
                                         [&](const auto* v) { return point->count(v->key) > 0; });
}

// r^T r of a whitened residual, summed as for an Eigen::VectorXd.
double WhitenedSquaredNorm(const double* residual, int rows) {
  return Eigen::Map<const Eigen::VectorXd>(residual, rows).squaredNorm();
}

// "SE2 of tangent size 3".
std::string Describe(lie::GroupKind kind, int dof) {
  return std::string(lie::GroupName(kind)) + " of tangent size " + std::to_string(dof);
}

}  // namespace

// The Ceres cost of consecutive factors over the same variables, their rows
// stacked in the order added (e.g. the four tag pairs of one robot pair's
// ranging epoch): one residual block for them all, since what Ceres does per
// residual block (its evaluation loop, the product structure of J^T J, the
// problem's bookkeeping) took more time than the factors' own arithmetic.
// Each member is evaluated by FactorCostFunction into its rows; a dropped
// member's rows are zero.
class FactorGraph::StackedCost final : public ceres::CostFunction {
 public:
  // Appends a factor over the same variables; returns its member index.
  int Add(std::shared_ptr<const factors::Factor> factor) {
    const int first_row = num_residuals();
    if (members_.empty()) {
      for (const factors::BlockSpec& block : factor->blocks()) {
        mutable_parameter_block_sizes()->push_back(block.ambient_size);
      }
    }
    set_num_residuals(first_row + factor->num_residuals());
    members_.push_back({std::move(factor), first_row, false});
    return static_cast<int>(members_.size()) - 1;
  }

  void Drop(int member) { members_[member].dropped = true; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    thread_local std::vector<double*> rows;
    rows.assign(sizes.size(), nullptr);
    for (const Member& member : members_) {
      const int m = member.factor->num_residuals();
      if (jacobians != nullptr) {
        for (size_t i = 0; i < sizes.size(); ++i) {
          if (jacobians[i] != nullptr) rows[i] = jacobians[i] + member.first_row * sizes[i];
        }
      }
      if (!member.dropped) {
        if (!factors::FactorCostFunction::EvaluateFactor(
                *member.factor, parameters, residuals + member.first_row,
                jacobians != nullptr ? rows.data() : nullptr)) {
          return false;
        }
        continue;
      }
      std::fill_n(residuals + member.first_row, m, 0.0);
      for (size_t i = 0; jacobians != nullptr && i < sizes.size(); ++i) {
        if (rows[i] != nullptr) std::fill_n(rows[i], m * sizes[i], 0.0);
      }
    }
    return true;
  }

 private:
  struct Member {
    std::shared_ptr<const factors::Factor> factor;
    int first_row;
    bool dropped;
  };
  std::vector<Member> members_;
};

// The graph's Gauss-Newton normal equations (filters/normal_equations.h):
// a column block per variable that factors involve, in the order added (J's
// columns in ComputeJacobian), a term per factor that is not dropped, and
// H's pattern over them and over every pair of variables of the `sets` it
// was built for (covariance sets, whose cross-covariances the selected
// inversion needs there). Valid while the graph's variables and factors do
// not change (Drop may: a dropped factor is skipped, and its blocks of the
// pattern add nothing).
class FactorGraph::GaussNewton {
 public:
  GaussNewton(const FactorGraph& graph, const std::vector<std::vector<const Variable*>>& sets) {
    std::vector<int> dims;
    column_of_.reserve(graph.insertion_order_.size());
    for (const Variable* variable : graph.insertion_order_) {
      if (variable->num_factors == 0) continue;  // not a column
      column_of_.emplace(variable, static_cast<int>(dims.size()));
      columns_.push_back(const_cast<Variable*>(variable));
      dims.push_back(lie::TangentDim(variable->value));
    }
    std::vector<int> term_begin{0}, term_variables;
    std::vector<int> jacobian_offsets;  // into buffer_, one per term variable
    for (const BoundFactor& bound : graph.factors_) {
      if (bound.dropped) continue;
      terms_.push_back(&bound);
      const int m = bound.factor->num_residuals();
      int size = m;
      for (const Variable* variable : bound.variables) {
        term_variables.push_back(column_of_.at(variable));
        parameters_.push_back(lie::AmbientData(variable->value));
        dofs_.push_back(lie::TangentDim(variable->value));
        jacobian_offsets.push_back(size);
        size += m * dofs_.back();
      }
      term_begin.push_back(static_cast<int>(term_variables.size()));
      buffer_.resize(std::max(buffer_.size(), static_cast<size_t>(size)));
    }
    // The Jacobians' places, once buffer_ has its final size.
    jacobians_.reserve(jacobian_offsets.size());
    for (const int offset : jacobian_offsets) jacobians_.push_back(buffer_.data() + offset);
    for (const std::vector<const Variable*>& set : sets) {  // terms without rows
      if (set.size() < 2) continue;
      for (const Variable* variable : set) term_variables.push_back(column_of_.at(variable));
      term_begin.push_back(static_cast<int>(term_variables.size()));
    }
    equations_.emplace(std::move(dims), std::move(term_begin), std::move(term_variables));
    squared_residuals_.assign(terms_.size(), 0.0);
  }

  NormalEquations& equations() { return *equations_; }
  int Offset(const Variable* variable) const { return equations_->offset(column_of_.at(variable)); }

  // Cost, H and g at the current values; false if a factor cannot be
  // evaluated there. With a linearization point, a factor whose variables
  // all have a value there is linearized there (Marginalize's convention),
  // which gives H; cost and g are then not those of the current values.
  bool Linearize(const Values* point = nullptr) {
    at_current_values_ = false;
    equations_->SetZero();
    std::vector<const double*> at_point;
    size_t first = 0;  // the term's first variable, in parameters_, dofs_ and jacobians_
    for (size_t f = 0; f < terms_.size(); ++f) {
      const BoundFactor& bound = *terms_[f];
      const BoundVariables& variables = bound.variables;
      const double* const* parameters = parameters_.data() + first;
      double** jacobians = jacobians_.data() + first;
      const int* dofs = dofs_.data() + first;
      first += variables.size();
      if (bound.dropped) continue;
      if (HasEvery(point, variables)) {
        at_point.clear();
        for (const Variable* v : variables) at_point.push_back(lie::AmbientData(point->at(v->key)));
        parameters = at_point.data();
      }
      const factors::Factor& factor = *bound.factor;
      if (!factor.Evaluate(parameters, buffer_.data(), jacobians)) return false;
      factor.noise().Whiten(buffer_.data());
      for (size_t i = 0; i < variables.size(); ++i) {
        factor.noise().WhitenJacobian(jacobians[i], dofs[i]);
      }
      const int rows = factor.num_residuals();
      squared_residuals_[f] = WhitenedSquaredNorm(buffer_.data(), rows);
      equations_->Add(static_cast<int>(f), rows, buffer_.data(), jacobians);
    }
    at_current_values_ = point == nullptr;
    return true;
  }

  // Per term, r^T r of its whitened residual at the last Linearize's values.
  const std::vector<double>& SquaredResiduals() const { return squared_residuals_; }
  // The terms' factors, in the order of SquaredResiduals.
  const std::vector<const BoundFactor*>& terms() const { return terms_; }

  double cost() const { return equations_->cost(); }
  const Eigen::VectorXd& Gradient() const { return equations_->gradient(); }
  double GradientMaxNorm() const { return Gradient().lpNorm<Eigen::Infinity>(); }
  std::optional<Eigen::VectorXd> Step() { return equations_->Step(kMinPivotRatio); }

  // The variables' ambient values, stacked.
  std::vector<double> Values() const {
    std::vector<double> out;
    for (const Variable* variable : columns_) {
      const double* data = lie::AmbientData(variable->value);
      out.insert(out.end(), data, data + lie::AmbientSize(variable->value));
    }
    return out;
  }
  // Whether cost, H and g are those of the current values (the last
  // Linearize was there, and neither the values nor the factors changed).
  bool AtCurrentValues() const { return at_current_values_; }
  void Stale() { at_current_values_ = false; }

  void SetValues(const std::vector<double>& values) {
    at_current_values_ = false;
    const double* next = values.data();
    for (Variable* variable : columns_) {
      const int size = lie::AmbientSize(variable->value);
      std::copy_n(next, size, lie::MutableAmbientData(variable->value));
      next += size;
    }
  }
  // X <- X (+) step, each variable on its manifold; false (the values partly
  // moved) where a manifold's Plus fails.
  bool Retract(const Eigen::VectorXd& step) {
    at_current_values_ = false;
    std::vector<double> moved;
    for (size_t v = 0; v < columns_.size(); ++v) {
      double* x = lie::MutableAmbientData(columns_[v]->value);
      moved.resize(lie::AmbientSize(columns_[v]->value));
      if (!columns_[v]->manifold->Plus(x, step.data() + equations_->offset(static_cast<int>(v)),
                                       moved.data())) {
        return false;
      }
      std::copy(moved.begin(), moved.end(), x);
    }
    return true;
  }

 private:
  std::unordered_map<const Variable*, int> column_of_;  // the batch looks up 1.7 million
  std::vector<Variable*> columns_;
  std::vector<const BoundFactor*> terms_;  // one per term with rows
  std::optional<NormalEquations> equations_;
  // The terms' parameters (their variables' values), one after another.
  std::vector<const double*> parameters_;
  std::vector<double> buffer_;  // the largest term's residual and Jacobians
  // Per term variable, as parameters_: its tangent size and where its
  // Jacobian goes in buffer_ (after the term's residual and the Jacobians of
  // its earlier variables).
  std::vector<int> dofs_;
  std::vector<double*> jacobians_;
  std::vector<double> squared_residuals_;  // per term
  bool at_current_values_ = false;
};

FactorGraph::FactorGraph(int max_stacked_rows) : max_stacked_rows_(max_stacked_rows) {
  if (max_stacked_rows_ < 1) {
    throw std::invalid_argument("FactorGraph: max_stacked_rows must be >= 1, got " +
                                std::to_string(max_stacked_rows_));
  }
}

FactorGraph::~FactorGraph() = default;

void FactorGraph::CloseStack() {
  if (problem_ == nullptr) {
    if (stack_breaks_.empty() || stack_breaks_.back() != factors_.size()) {
      stack_breaks_.push_back(factors_.size());
    }
    return;
  }
  if (open_stack_ == nullptr) return;
  problem_->AddResidualBlock(open_stack_.release(), nullptr, open_stack_blocks_);
}

void FactorGraph::Stack(BoundFactor& bound) {
  const BoundVariables& variables = bound.variables;
  const bool same_variables =
      open_stack_ != nullptr &&
      std::equal(variables.begin(), variables.end(), open_stack_blocks_.begin(),
                 open_stack_blocks_.end(), [](const Variable* variable, const double* block) {
                   return lie::AmbientData(variable->value) == block;
                 });
  if (!same_variables ||
      open_stack_->num_residuals() + bound.factor->num_residuals() > max_stacked_rows_) {
    CloseStack();
    open_stack_ = std::make_unique<StackedCost>();
    open_stack_blocks_.clear();
    for (Variable* variable : variables) {
      open_stack_blocks_.push_back(lie::MutableAmbientData(variable->value));
    }
  }
  bound.stack = open_stack_.get();
  bound.member = open_stack_->Add(bound.factor);
  if (bound.dropped) bound.stack->Drop(bound.member);
}

ceres::Problem& FactorGraph::CeresProblem() {
  if (problem_ != nullptr) return *problem_;
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(options);
  for (const Variable* variable : insertion_order_) {
    problem_->AddParameterBlock(const_cast<double*>(lie::AmbientData(variable->value)),
                                lie::AmbientSize(variable->value), variable->manifold.get());
  }
  // The stacks the factors would have formed had the problem been built as
  // they came (a Solve or Marginalize closed the open one).
  auto next_break = stack_breaks_.begin();
  for (size_t f = 0; f < factors_.size(); ++f) {
    for (; next_break != stack_breaks_.end() && *next_break <= f; ++next_break) CloseStack();
    if (!factors_[f].marginalized) Stack(factors_[f]);
  }
  for (; next_break != stack_breaks_.end(); ++next_break) CloseStack();
  stack_breaks_.clear();
  return *problem_;
}

void FactorGraph::AddVariable(const lie::BlockKey& key, const lie::BlockValue& initial) {
  if (variables_.count(key) > 0) {
    throw std::invalid_argument("FactorGraph::AddVariable: variable " + lie::ToString(key) +
                                " already exists");
  }
  const int ambient = lie::AmbientSize(initial);
  if (!lie::AllFinite(Eigen::Map<const Eigen::VectorXd>(lie::AmbientData(initial), ambient))) {
    throw std::invalid_argument("FactorGraph::AddVariable: initial value of " + lie::ToString(key) +
                                " is not finite");
  }
  StructureChanged();
  Variable& variable = variables_[key];
  insertion_order_.push_back(&variable);
  variable.key = key;
  variable.value = initial;
  variable.manifold = lie::MakeManifold(lie::KindOf(initial), lie::TangentDim(initial));
  if (problem_ != nullptr) {
    problem_->AddParameterBlock(lie::MutableAmbientData(variable.value), ambient,
                                variable.manifold.get());
  }
}

FactorGraph::Variable& FactorGraph::BoundVariable(const factors::Factor& factor, size_t index) {
  const factors::BlockSpec& spec = factor.blocks()[index];
  // Built only for an error: every factor of a batch passes here.
  const auto block = [&] { return factor.type() + " block " + std::to_string(index); };
  for (size_t other = 0; other < index; ++other) {
    if (factor.blocks()[other].key == spec.key) {
      throw std::invalid_argument("FactorGraph::AddFactor: " + block() + " names " +
                                  lie::ToString(spec.key) + ", as block " + std::to_string(other) +
                                  " does");
    }
  }
  const auto it = variables_.find(spec.key);
  if (it == variables_.end()) {
    throw std::invalid_argument("FactorGraph::AddFactor: " + block() + " names " +
                                lie::ToString(spec.key) + ", which is not a variable");
  }
  const lie::BlockValue& value = it->second.value;
  if (lie::KindOf(value) != spec.kind || lie::TangentDim(value) != spec.dof) {
    throw std::invalid_argument("FactorGraph::AddFactor: " + block() + " is " +
                                Describe(spec.kind, spec.dof) + ", variable " +
                                lie::ToString(spec.key) + " is " +
                                Describe(lie::KindOf(value), lie::TangentDim(value)));
  }
  return it->second;
}

void FactorGraph::AddFactor(std::shared_ptr<const factors::Factor> factor) {
  if (factor == nullptr) throw std::invalid_argument("FactorGraph::AddFactor: no factor");
  BoundVariables bound;
  for (size_t i = 0; i < factor->blocks().size(); ++i) bound.push_back(&BoundVariable(*factor, i));
  StructureChanged();
  for (Variable* variable : bound) ++variable->num_factors;
  factors_.push_back({std::move(factor), std::move(bound), nullptr, 0});
  if (problem_ != nullptr) Stack(factors_.back());
}

void FactorGraph::Drop(size_t index) {
  if (index >= factors_.size()) {
    throw std::out_of_range("FactorGraph::Drop: factor " + std::to_string(index) + " of " +
                            std::to_string(factors_.size()));
  }
  BoundFactor& bound = factors_[index];
  if (bound.dropped) return;
  bound.dropped = true;
  if (bound.stack != nullptr) bound.stack->Drop(bound.member);
  if (equations_ != nullptr) equations_->Stale();  // its sums hold the factor
  for (Variable* variable : bound.variables) {
    if (--variable->num_factors == 0) StructureChanged();  // it leaves J's columns
  }
}

void FactorGraph::StructureChanged() { equations_.reset(); }

std::vector<size_t> FactorGraph::FactorsOf(const std::vector<const Variable*>& variables) const {
  std::vector<size_t> out;
  for (size_t f = 0; f < factors_.size(); ++f) {
    const BoundFactor& bound = factors_[f];
    if (bound.marginalized) continue;
    for (const Variable* variable : bound.variables) {
      if (std::find(variables.begin(), variables.end(), variable) != variables.end()) {
        out.push_back(f);
        break;
      }
    }
  }
  return out;
}

std::optional<factors::WhitenedLinearization> FactorGraph::LinearizeAt(const BoundFactor& bound,
                                                                       const Values* point) const {
  const bool at_point = HasEvery(point, bound.variables);
  std::vector<const double*> parameters;
  for (const Variable* variable : bound.variables) {
    parameters.push_back(lie::AmbientData(at_point ? point->at(variable->key) : variable->value));
  }
  std::optional<factors::WhitenedLinearization> linearization =
      factors::LinearizeWhitened(*bound.factor, parameters.data());
  if (!linearization || !at_point) return linearization;
  // Moved along the step to the current values: r + sum_i J_i (X_i (-) X_point_i).
  for (size_t i = 0; i < bound.variables.size(); ++i) {
    const Variable* variable = bound.variables[i];
    linearization->residual +=
        linearization->jacobians[i] * MinusValue(variable->value, point->at(variable->key));
  }
  return linearization;
}

void FactorGraph::Remove(const std::vector<const Variable*>& variables,
                         const std::vector<size_t>& factors) {
  StructureChanged();
  // Ceres removes a parameter block with the residual blocks over it: a
  // stack's members are over the same variables, so they all go. (The
  // problem is built first: a removal reorders Ceres' blocks, and a problem
  // built after it would hold them in another order, which changes a Ceres
  // solve's rounding.)
  for (const Variable* variable : variables) {
    CeresProblem().RemoveParameterBlock(const_cast<double*>(lie::AmbientData(variable->value)));
  }
  for (size_t f : factors) {
    BoundFactor& bound = factors_[f];
    if (!bound.dropped) {
      for (Variable* variable : bound.variables) --variable->num_factors;
    }
    bound = BoundFactor{nullptr, {}, nullptr, 0, true, true};
  }
  for (const Variable* variable : variables) {
    insertion_order_.erase(std::find(insertion_order_.begin(), insertion_order_.end(), variable));
    const lie::BlockKey key = variable->key;  // erase destroys the variable
    variables_.erase(key);
  }
}

std::shared_ptr<const factors::Factor> FactorGraph::Marginalize(
    const std::vector<lie::BlockKey>& keys, const Values* linearization_point) {
  CloseStack();  // an open stack's factors are in the problem from here on
  std::vector<const Variable*> marginalized;
  for (const lie::BlockKey& key : keys) {
    const Variable* variable = &Find(key, "Marginalize");
    if (std::find(marginalized.begin(), marginalized.end(), variable) != marginalized.end()) {
      throw std::invalid_argument("FactorGraph::Marginalize: variable " + lie::ToString(key) +
                                  " is named twice");
    }
    marginalized.push_back(variable);
  }
  const std::vector<size_t> factors = FactorsOf(marginalized);
  // The columns: M in the order asked, then the blanket K in order of
  // appearance in the factors.
  std::vector<const Variable*> columns = marginalized;
  std::map<const Variable*, int> offsets;
  int dim = 0;
  const auto add_column = [&](const Variable* variable) {
    if (offsets.count(variable) > 0) return;
    if (offsets.size() >= marginalized.size()) columns.push_back(variable);
    offsets[variable] = dim;
    dim += lie::TangentDim(variable->value);
  };
  for (const Variable* variable : marginalized) add_column(variable);
  const int dim_m = dim;
  int rows = 0;
  for (size_t f : factors) {
    if (factors_[f].dropped) continue;
    for (const Variable* variable : factors_[f].variables) add_column(variable);
    rows += factors_[f].factor->num_residuals();
  }
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(rows, dim);
  Eigen::VectorXd r(rows);
  int row = 0;
  for (size_t f : factors) {
    const BoundFactor& bound = factors_[f];
    if (bound.dropped) continue;
    const std::optional<factors::WhitenedLinearization> linearization =
        LinearizeAt(bound, linearization_point);
    if (!linearization) {
      throw std::runtime_error("FactorGraph::Marginalize: factor " + bound.factor->type() +
                               " cannot be evaluated at the current values");
    }
    const int m = bound.factor->num_residuals();
    r.segment(row, m) = linearization->residual;
    for (size_t i = 0; i < bound.variables.size(); ++i) {
      const int offset = offsets.at(bound.variables[i]);
      j.block(row, offset, m, linearization->jacobians[i].cols()) += linearization->jacobians[i];
    }
    row += m;
  }
  const Eigen::MatrixXd h = j.transpose() * j;
  const Eigen::VectorXd b = j.transpose() * r;
  const int dim_k = dim - dim_m;
  const Eigen::LLT<Eigen::MatrixXd> h_mm(h.topLeftCorner(dim_m, dim_m));
  if (h_mm.info() != Eigen::Success || !(h_mm.rcond() >= kMinReciprocalCondition)) {
    throw std::runtime_error(
        "FactorGraph::Marginalize: the marginalized variables are not fully constrained");
  }
  // Lambda = V D V^T over its informative directions (eigenvalues above
  // rounding): A = D^1/2 V^T, r_0 = D^-1/2 V^T b, so that A^T A = Lambda and
  // A^T r_0 = b; a marginal that informs nothing leaves no factor.
  std::shared_ptr<const factors::Factor> prior;
  if (dim_k > 0) {
    const Eigen::MatrixXd h_km = h.bottomLeftCorner(dim_k, dim_m);
    Eigen::MatrixXd lambda =
        h.bottomRightCorner(dim_k, dim_k) - h_km * h_mm.solve(h_km.transpose());
    lambda = 0.5 * (lambda + lambda.transpose());
    const Eigen::VectorXd gradient = b.tail(dim_k) - h_km * h_mm.solve(b.head(dim_m));
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(lambda);
    const Eigen::VectorXd& d = eigen.eigenvalues();
    const double floor = kMinReciprocalCondition * d.cwiseAbs().maxCoeff();
    std::vector<int> kept;
    for (int i = 0; i < dim_k; ++i) {
      if (d(i) > floor) kept.push_back(i);
    }
    if (!kept.empty()) {
      const Eigen::MatrixXd v = eigen.eigenvectors()(Eigen::all, kept);
      const Eigen::VectorXd sqrt_d = d(kept).cwiseSqrt();
      lie::CompositeState point;
      for (size_t c = marginalized.size(); c < columns.size(); ++c) {
        point.AddValue(columns[c]->key, columns[c]->value);
      }
      prior = std::make_shared<factors::LinearizedPrior>(
          std::move(point), sqrt_d.asDiagonal() * v.transpose(),
          sqrt_d.cwiseInverse().asDiagonal() * (v.transpose() * gradient));
    }
  }
  Remove(marginalized, factors);
  if (prior != nullptr) AddFactor(prior);
  return prior;
}

// Where the last Gauss-Newton step of a solve was linearized
// (SolveOptions::record_linearization_point): the iterate before each
// accepted step. Ceres calls it at iteration 0 (the start) and after each
// iteration, with the parameter blocks at the current iterate (the solver's
// update_state_every_iteration), a rejected step leaving them unchanged.
class LinearizationPointRecorder final : public ceres::IterationCallback {
 public:
  explicit LinearizationPointRecorder(std::function<FactorGraph::Values()> values)
      : values_(std::move(values)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || summary.step_is_successful) {
      before_ = std::move(current_);
      current_ = values_();
      last_accepted_ = summary.iteration > 0;
    } else {
      last_accepted_ = false;
    }
    return ceres::SOLVER_CONTINUE;
  }
  FactorGraph::Values Take() { return std::move(last_accepted_ ? before_ : current_); }

 private:
  std::function<FactorGraph::Values()> values_;
  FactorGraph::Values before_, current_;
  bool last_accepted_ = false;
};

FactorGraph::GaussNewton& FactorGraph::KeptEquations() {
  if (equations_ == nullptr) {
    equations_ = std::make_unique<GaussNewton>(*this, std::vector<std::vector<const Variable*>>{});
  }
  return *equations_;
}

SolveSummary FactorGraph::SolveGaussNewton(const SolveOptions& options) {
  if (options.linear_algebra != LinearAlgebra::kSparse || options.record_linearization_point) {
    throw std::invalid_argument(
        "FactorGraph::Solve: Gauss-Newton takes sparse linear algebra and records no "
        "linearization point");
  }
  const auto start = std::chrono::steady_clock::now();
  GaussNewton& solver = KeptEquations();
  SolveSummary out;
  const auto finish = [&](const std::string& why) {
    out.solve_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out.report = "Gauss-Newton, " + std::to_string(out.iterations) + " steps (" +
                 std::to_string(out.rejected_steps) + " halvings), cost " +
                 std::to_string(out.initial_cost) + " -> " + std::to_string(out.final_cost) + ": " +
                 why;
    return out;
  };
  if (!solver.Linearize()) return finish("a factor cannot be evaluated at the initial values");
  out.initial_cost = out.final_cost = solver.cost();
  out.usable = true;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    if (solver.GradientMaxNorm() <= options.gradient_tolerance) {
      out.converged = true;
      return finish("gradient tolerance");
    }
    std::optional<Eigen::VectorXd> step = solver.Step();
    if (!step) {  // Levenberg-Marquardt's damping takes it from here
      SolveOptions damped = options;
      damped.minimizer = Minimizer::kLevenbergMarquardt;
      SolveSummary rest = Solve(damped);
      rest.initial_cost = out.initial_cost;
      rest.report = finish("J^T J fails the pivot test").report +
                    "; Levenberg-Marquardt from there: " + rest.report;
      return rest;
    }
    // The linearized cost's decrease along the step, -g^T delta / 2 (H delta
    // = -g): within the tolerance, the step is not taken (as Ceres does not
    // take one whose cost change is), nor the factors evaluated for it.
    if (-0.5 * solver.Gradient().dot(*step) <= options.function_tolerance * out.final_cost) {
      out.converged = true;
      return finish("function tolerance");
    }
    const std::vector<double> values = solver.Values();
    const double x_norm = Eigen::Map<const Eigen::VectorXd>(values.data(), values.size()).norm();
    if (step->norm() <= options.parameter_tolerance * (x_norm + options.parameter_tolerance)) {
      out.converged = true;
      return finish("parameter tolerance");
    }
    ++out.iterations;
    const double cost = out.final_cost;
    double change = 0.0;  // the cost's decrease, once a step lowers it
    for (int halving = 0;; ++halving) {
      if (solver.Retract(*step) && solver.Linearize()) {
        change = cost - solver.cost();
        // A rise within the tolerance (rounding at the minimum) ends the
        // solve where it was.
        if (change >= 0.0 || -change <= options.function_tolerance * cost) break;
      }
      solver.SetValues(values);
      ++out.rejected_steps;
      if (halving == kMaxHalvings) return finish("no step lowers the cost");
      *step *= 0.5;
    }
    if (change < 0.0) {
      solver.SetValues(values);
      out.converged = true;
      return finish("function tolerance (the step raised the cost by rounding; not taken)");
    }
    out.final_cost = solver.cost();
    if (change <= options.function_tolerance * cost) {
      out.converged = true;
      return finish("function tolerance");
    }
  }
  return finish("iteration limit");
}

SolveSummary FactorGraph::Solve(const SolveOptions& options) {
  CloseStack();
  if (options.minimizer == Minimizer::kGaussNewton) return SolveGaussNewton(options);
  if (equations_ != nullptr) equations_->Stale();  // Ceres moves the values
  ceres::Solver::Options solver = SolverOptions(options);
  std::optional<LinearizationPointRecorder> recorder;
  if (options.record_linearization_point) {
    recorder.emplace([this] {
      Values values;
      for (const auto& [key, variable] : variables_)
        values.emplace_hint(values.end(), key, variable.value);
      return values;
    });
    solver.update_state_every_iteration = true;
    solver.callbacks.push_back(&*recorder);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &CeresProblem(), &summary);
  SolveSummary out;
  if (recorder) out.linearization_point = recorder->Take();
  out.usable = summary.IsSolutionUsable();
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.iterations = static_cast<int>(summary.iterations.size());
  for (const ceres::IterationSummary& iteration : summary.iterations) {
    if (!iteration.step_is_successful) ++out.rejected_steps;
  }
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.solve_time_s = summary.total_time_in_seconds;
  out.report = summary.BriefReport();
  return out;
}

const FactorGraph::Variable& FactorGraph::Find(const lie::BlockKey& key, const char* caller) const {
  const auto it = variables_.find(key);
  if (it == variables_.end()) {
    throw std::invalid_argument(std::string("FactorGraph::") + caller + ": no variable " +
                                lie::ToString(key));
  }
  return it->second;
}

const lie::BlockValue& FactorGraph::Value(const lie::BlockKey& key) const {
  return Find(key, "Value").value;
}

std::vector<lie::BlockKey> FactorGraph::Keys() const {
  std::vector<lie::BlockKey> keys;
  keys.reserve(variables_.size());
  for (const auto& entry : variables_) keys.push_back(entry.first);
  return keys;
}

std::vector<double> FactorGraph::WhitenedSquaredResiduals() const {
  std::vector<double> out(factors_.size(), std::numeric_limits<double>::quiet_NaN());
  // Drop makes the kept equations stale: at the current values, their terms
  // are the factors that are not dropped.
  if (equations_ != nullptr && equations_->AtCurrentValues()) {
    const std::vector<const BoundFactor*>& terms = equations_->terms();
    for (size_t t = 0; t < terms.size(); ++t) {
      out[static_cast<size_t>(terms[t] - factors_.data())] = equations_->SquaredResiduals()[t];
    }
    return out;
  }
  std::vector<const double*> parameters;
  std::vector<double> residual;
  for (size_t f = 0; f < factors_.size(); ++f) {
    const BoundFactor& bound = factors_[f];
    if (bound.dropped) continue;
    parameters.clear();
    for (const Variable* variable : bound.variables) {
      parameters.push_back(lie::AmbientData(variable->value));
    }
    const factors::Factor& factor = *bound.factor;
    residual.resize(static_cast<size_t>(factor.num_residuals()));
    if (!factor.Evaluate(parameters.data(), residual.data(), nullptr)) continue;
    factor.noise().Whiten(residual.data());
    out[f] = WhitenedSquaredNorm(residual.data(), factor.num_residuals());
  }
  return out;
}

std::vector<std::vector<const FactorGraph::Variable*>> FactorGraph::SetVariables(
    const std::vector<std::vector<lie::BlockKey>>& sets) const {
  std::vector<std::vector<const Variable*>> out;
  for (const std::vector<lie::BlockKey>& set : sets) {
    std::vector<const Variable*>& variables = out.emplace_back();
    for (const lie::BlockKey& key : set) {
      const Variable* variable = &Find(key, "MarginalCovariances");
      if (std::find(variables.begin(), variables.end(), variable) != variables.end()) {
        throw std::invalid_argument("FactorGraph::MarginalCovariances: variable " +
                                    lie::ToString(key) + " is asked for twice in one set");
      }
      variables.push_back(variable);
    }
  }
  return out;
}

std::optional<FactorGraph::Jacobian> FactorGraph::ComputeJacobian(const Values* point) const {
  Jacobian out;
  int dim = 0;
  for (const Variable* variable : insertion_order_) {
    if (variable->num_factors == 0) continue;  // not a column of J
    out.offsets[variable] = dim;
    dim += lie::TangentDim(variable->value);
  }
  std::vector<Eigen::Triplet<double>> triplets;
  int rows = 0;
  for (const BoundFactor& bound : factors_) {
    if (bound.dropped) continue;
    const std::optional<factors::WhitenedLinearization> linearization = LinearizeAt(bound, point);
    if (!linearization) return std::nullopt;
    const std::vector<Eigen::MatrixXd>* blocks = &linearization->jacobians;
    for (size_t i = 0; i < blocks->size(); ++i) {
      AddBlock((*blocks)[i], rows, out.offsets.at(bound.variables[i]), triplets);
    }
    rows += bound.factor->num_residuals();
  }
  out.whitened.resize(rows, dim);
  out.whitened.setFromTriplets(triplets.begin(), triplets.end());
  return out;
}

std::optional<std::vector<Eigen::MatrixXd>> FactorGraph::MarginalCovariances(
    const std::vector<std::vector<lie::BlockKey>>& sets, const SolveOptions& options,
    const Values* linearization_point) {
  const std::vector<std::vector<const Variable*>> set_variables = SetVariables(sets);
  for (const auto& variables : set_variables) {
    for (const Variable* variable : variables) {
      if (variable->num_factors == 0) return std::nullopt;
    }
  }
  if (options.linear_algebra == LinearAlgebra::kSparse) {
    // Sets that pair variables need blocks of their own in H's pattern.
    std::unique_ptr<GaussNewton> paired;
    if (std::any_of(set_variables.begin(), set_variables.end(),
                    [](const auto& set) { return set.size() > 1; })) {
      paired = std::make_unique<GaussNewton>(*this, set_variables);
    }
    GaussNewton& equations = paired != nullptr ? *paired : KeptEquations();
    const bool reuse = linearization_point == nullptr && equations.AtCurrentValues();
    if (!reuse && !equations.Linearize(linearization_point)) return std::nullopt;
    const SparseLdlt* ldlt = reuse ? equations.equations().CurrentFactorization() : nullptr;
    if (ldlt == nullptr) ldlt = equations.equations().Factorize(kMinPivotRatio);
    if (ldlt == nullptr) return std::nullopt;
    const SelectedInverse inverse = SelectedInverse::FromFactorization(*ldlt);
    return Assemble(set_variables, [&](const Variable* a, const Variable* b, int rows, int cols) {
      return inverse.Block(equations.Offset(a), equations.Offset(b), rows, cols);
    });
  }
  const std::optional<Jacobian> jacobian = ComputeJacobian(linearization_point);
  if (!jacobian) return std::nullopt;
  const std::map<const Variable*, int>& offsets = jacobian->offsets;
  const Eigen::MatrixXd j(jacobian->whitened);
  const Eigen::LLT<Eigen::MatrixXd> llt(j.transpose() * j);
  if (llt.info() != Eigen::Success || !(llt.rcond() >= kMinReciprocalCondition)) {
    return std::nullopt;
  }
  const Eigen::MatrixXd sigma = llt.solve(Eigen::MatrixXd::Identity(j.cols(), j.cols()));
  return Assemble(set_variables, [&](const Variable* a, const Variable* b, int rows, int cols) {
    return Eigen::MatrixXd(sigma.block(offsets.at(a), offsets.at(b), rows, cols));
  });
}

}  // namespace dclipse::filters
