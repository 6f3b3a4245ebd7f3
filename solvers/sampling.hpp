#pragma once
// Sampling back-ends: evaluate a fixed set of points and keep the best. The full-factorial
// grid (the papers' own method), Latin hypercube, Sobol and points from a list. Points are
// evaluated in blocks, concurrently when the problem is thread-safe; the record keeps the
// set's order, so results do not depend on the thread count. The same point sets give
// multi-start its start points.
#include <cstdint>
#include <memory>
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

class PointSet {
 public:
  virtual ~PointSet() = default;
  virtual long long size() const = 0;
  virtual int dimension() const = 0;
  virtual void Point(long long index, Eigen::Ref<Eigen::VectorXd> x) const = 0;
};

// lo, lo + step, ... up to hi; hi itself is added when the steps do not land on it.
// Throws InvalidProblemError for a step that is not a positive finite number.
std::vector<double> GridAxis(double lo, double hi, double step);
// How many nodes GridAxis(lo, hi, step) has, without making them.
double GridAxisSize(double lo, double hi, double step);

// Every combination of the axes' values, the last axis varying fastest.
std::unique_ptr<PointSet> GridPoints(std::vector<std::vector<double>> axes);

// The measure of a region known at the nodes of a full-factorial grid (`inside`, one entry
// per node in GridPoints order): the trapezoid rule over its indicator, each node weighing
// the product over the axes of half the spacings on either side (an axis of one node
// weighs 1). `uncertainty`: half the weight of the nodes with an axis neighbour of the
// other verdict, the cells the boundary runs through; the rule's error for a region with a
// smooth boundary is of that order.
struct GridMeasure {
  double measure = 0.0;
  double uncertainty = 0.0;
};
GridMeasure MeasureOnGrid(const std::vector<std::vector<double>>& axes, const std::vector<char>& inside);
// The rows of `points` (one point per row).
std::unique_ptr<PointSet> ListPoints(Eigen::MatrixXd points);
// n points, one in each of n equal strata of every variable, strata paired at random.
std::unique_ptr<PointSet> LatinHypercube(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int n,
                                         std::uint64_t seed);
// The first n points of the Sobol sequence (Joe-Kuo directions, from Boost.Random), from
// index 0, randomised by a digital shift drawn from `seed` when `scramble` is set (the
// shifted points keep the sequence's stratification).
std::unique_ptr<PointSet> Sobol(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int n,
                                std::uint64_t seed, bool scramble);

class SamplingSolver final : public Solver {
 public:
  SamplingSolver(std::string name, std::unique_ptr<PointSet> points)
      : name_(std::move(name)), points_(std::move(points)) {}

  std::string name() const override { return name_; }
  SolverCapabilities capabilities() const override {
    return {.inequality_constraints = true, .equality_constraints = false, .needs_finite_bounds = true,
            .needs_budget = false, .uses_gradient = false, .can_skip_failures = true};
  }
  const PointSet& points() const { return *points_; }

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  std::string name_;
  std::unique_ptr<PointSet> points_;
};

}  // namespace rehabopt
