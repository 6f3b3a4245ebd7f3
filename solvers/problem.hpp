#pragma once
// What a solver sees: n bounded variables, one objective, m constraints lb <= g(x) <= ub
// (one-sided with +-inf, equality with lb == ub). Values are in SI; the objective is the
// problem's own value and sense (solvers negate internally when maximising).
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "evaluators/evaluator.hpp"

namespace rehabopt {

struct PointValue {
  double objective = 0.0;
  std::vector<double> constraints;
  std::vector<double> residuals;  // least-squares problems: objective = sum of squares
  std::vector<double> outputs;  // every other number worth recording at this point
  EvalStatus status;
};

// Derivatives by x at one point, each sized by the caller: objective (n), constraints
// (m x n), residuals (r x n).
struct PointDerivatives {
  Eigen::VectorXd objective;
  Eigen::MatrixXd constraints;
  Eigen::MatrixXd residuals;

  void Resize(int n, int m, int r) {
    objective.resize(n);
    constraints.resize(m, n);
    residuals.resize(r, n);
  }
};

// One side of a constraint as back-ends that take g(x) <= 0 and h(x) == 0 see it:
// sign * (g[index] - bound).
struct ConstraintComponent {
  int index;
  double sign;
  double bound;
};
struct ConstraintComponents {
  std::vector<ConstraintComponent> equalities, inequalities;  // == 0; <= 0
};

class OptimizationProblem;
// lb == ub: one equality; otherwise an inequality for each finite bound.
ConstraintComponents SplitConstraints(const OptimizationProblem& problem);

class OptimizationProblem {
 public:
  virtual ~OptimizationProblem() = default;

  virtual std::vector<std::string> variable_names() const = 0;
  virtual Eigen::VectorXd lower() const = 0;
  virtual Eigen::VectorXd upper() const = 0;
  virtual Eigen::VectorXd initial() const = 0;
  virtual Eigen::VectorXd constraint_lower() const { return {}; }
  virtual Eigen::VectorXd constraint_upper() const { return {}; }
  virtual bool maximize() const { return false; }
  // True when Evaluate may run concurrently on one instance.
  virtual bool thread_safe() const { return false; }
  virtual bool has_gradient() const { return false; }

  // A multi-objective problem: how many objectives, and their values at a point, each to be
  // minimised (maximised ones negated). One objective: the objective itself.
  virtual int num_objectives() const { return 1; }
  virtual std::vector<double> MinimisedObjectives(const PointValue& value) const {
    return {maximize() ? -value.objective : value.objective};
  }

  // > 0 for a least-squares problem: the objective is the sum of the residuals' squares.
  virtual int num_residuals() const { return 0; }
  int num_variables() const { return static_cast<int>(lower().size()); }
  int num_constraints() const { return static_cast<int>(constraint_lower().size()); }

  // A numerical failure goes into value.status; exceptions mean bugs or bad input.
  virtual void Evaluate(std::span<const double> x, PointValue& value) const = 0;
  // Also the derivatives (sized by the caller). Only when has_gradient().
  virtual void EvaluateWithGradient(std::span<const double> x, PointValue& value, PointDerivatives& d) const;
  // Told the points of a batch before they are evaluated one by one: a problem that can
  // compute many points elsewhere (other MPI ranks) does so here, and Evaluate then gives
  // those values.
  virtual void Prefetch(const std::vector<Eigen::VectorXd>& /*xs*/) const {}
};

}  // namespace rehabopt
