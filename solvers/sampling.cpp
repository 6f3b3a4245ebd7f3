#include "solvers/sampling.hpp"

#include <boost/random/sobol.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace rehabopt {
namespace {

class Grid final : public PointSet {
 public:
  explicit Grid(std::vector<std::vector<double>> axes) : axes_(std::move(axes)) {}
  long long size() const override {
    long long n = 1;
    for (const auto& a : axes_) n *= static_cast<long long>(a.size());
    return n;
  }
  int dimension() const override { return static_cast<int>(axes_.size()); }
  void Point(long long index, Eigen::Ref<Eigen::VectorXd> x) const override {
    for (int i = dimension() - 1; i >= 0; --i) {  // mixed-radix digits, last axis fastest
      const auto n = static_cast<long long>(axes_[i].size());
      x[i] = axes_[i][index % n];
      index /= n;
    }
  }

 private:
  std::vector<std::vector<double>> axes_;
};

class List final : public PointSet {
 public:
  explicit List(Eigen::MatrixXd points) : points_(std::move(points)) {}
  long long size() const override { return points_.rows(); }
  int dimension() const override { return static_cast<int>(points_.cols()); }
  void Point(long long index, Eigen::Ref<Eigen::VectorXd> x) const override { x = points_.row(index).transpose(); }

 private:
  Eigen::MatrixXd points_;
};

void CheckBox(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int n, const char* what) {
  if (n < 1) throw InvalidProblemError(std::string(what) + ": the number of points must be >= 1");
  if (lower.size() != upper.size()) throw InvalidProblemError(std::string(what) + ": bounds of unequal size");
  for (int i = 0; i < lower.size(); ++i) {
    if (!(std::isfinite(lower[i]) && std::isfinite(upper[i]) && lower[i] <= upper[i])) {
      throw InvalidProblemError(std::string(what) + ": needs finite bounds lower <= upper");
    }
  }
}

}  // namespace

double GridAxisSize(double lo, double hi, double step) {
  if (!(std::isfinite(step) && step > 0.0)) {
    throw InvalidProblemError("grid step must be a positive finite number, got " + std::to_string(step));
  }
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi)) {
    throw InvalidProblemError("grid axis needs finite bounds lo <= hi");
  }
  const double count = std::floor((hi - lo) / step + 1e-9);
  // The upper bound is a node of its own unless the last step lands on it (to round-off
  // relative to the smaller of step and width: a step wider than the axis still ends at hi).
  const bool upper_added = hi - std::min(lo + count * step, hi) > 1e-9 * std::min(step, hi - lo);
  return count + 1.0 + (upper_added ? 1.0 : 0.0);
}

std::vector<double> GridAxis(double lo, double hi, double step) {
  const double size = GridAxisSize(lo, hi, step);
  if (size > 1e7) throw InvalidProblemError("grid step " + std::to_string(step) + " gives more than 1e7 nodes on one axis");
  std::vector<double> nodes;
  for (double k = 0; k < size; k += 1.0) nodes.push_back(std::min(lo + k * step, hi));  // no round-off past hi
  return nodes;
}

GridMeasure MeasureOnGrid(const std::vector<std::vector<double>>& axes, const std::vector<char>& inside) {
  const std::size_t d = axes.size();
  std::vector<std::vector<double>> weights(d);
  std::vector<std::size_t> stride(d, 1);
  std::size_t nodes = 1;
  for (std::size_t i = d; i-- > 0;) {
    const std::vector<double>& a = axes[i];
    stride[i] = nodes;
    nodes *= a.size();
    weights[i].assign(a.size(), 1.0);
    for (std::size_t k = 0; a.size() > 1 && k < a.size(); ++k) {
      weights[i][k] = 0.5 * ((k + 1 < a.size() ? a[k + 1] : a[k]) - (k > 0 ? a[k - 1] : a[k]));
    }
  }
  if (inside.size() != nodes) {
    throw std::invalid_argument("MeasureOnGrid: expected " + std::to_string(nodes) + " verdicts, got " +
                                std::to_string(inside.size()));
  }
  GridMeasure m;
  std::vector<std::size_t> digit(d, 0);
  for (std::size_t n = 0; n < nodes; ++n) {
    double w = 1.0;
    bool boundary = false;
    for (std::size_t i = 0; i < d; ++i) {
      w *= weights[i][digit[i]];
      if (digit[i] > 0 && inside[n - stride[i]] != inside[n]) boundary = true;
      if (digit[i] + 1 < axes[i].size() && inside[n + stride[i]] != inside[n]) boundary = true;
    }
    if (inside[n]) m.measure += w;
    if (boundary) m.uncertainty += 0.5 * w;
    for (std::size_t i = d; i-- > 0;) {  // the next node: last axis fastest
      if (++digit[i] < axes[i].size()) break;
      digit[i] = 0;
    }
  }
  return m;
}

std::unique_ptr<PointSet> GridPoints(std::vector<std::vector<double>> axes) {
  return std::make_unique<Grid>(std::move(axes));
}

std::unique_ptr<PointSet> ListPoints(Eigen::MatrixXd points) { return std::make_unique<List>(std::move(points)); }

std::unique_ptr<PointSet> LatinHypercube(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int n,
                                         std::uint64_t seed) {
  CheckBox(lower, upper, n, "latin hypercube");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd points(n, lower.size());
  std::vector<int> strata(n);
  for (int d = 0; d < lower.size(); ++d) {
    std::iota(strata.begin(), strata.end(), 0);
    std::shuffle(strata.begin(), strata.end(), rng);
    for (int k = 0; k < n; ++k) {
      points(k, d) = lower[d] + (upper[d] - lower[d]) * (strata[k] + u(rng)) / n;
    }
  }
  return ListPoints(std::move(points));
}

std::unique_ptr<PointSet> Sobol(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, int n,
                                std::uint64_t seed, bool scramble) {
  CheckBox(lower, upper, n, "sobol");
  const auto dim = static_cast<int>(lower.size());
  if (dim < 1 || dim > BOOST_RANDOM_SOBOL_MAX_DIMENSION) {
    throw InvalidProblemError("sobol: dimension " + std::to_string(dim) + " is out of range");
  }
  std::vector<std::uint64_t> shift(dim, 0);
  if (scramble) {
    std::mt19937_64 rng(seed);
    for (auto& s : shift) s = rng();
  }
  // Boost's generator starts at index 1; index 0 is the origin.
  boost::random::sobol gen(static_cast<unsigned>(dim));
  Eigen::MatrixXd points(n, dim);
  for (int k = 0; k < n; ++k) {
    for (int d = 0; d < dim; ++d) {
      const std::uint64_t bits = (k == 0 ? 0 : gen()) ^ shift[d];
      points(k, d) = lower[d] + (upper[d] - lower[d]) * std::ldexp(static_cast<double>(bits >> 11), -53);
    }
  }
  return ListPoints(std::move(points));
}

void SamplingSolver::Validate(const OptimizationProblem& problem, const SolverOptions& options) const {
  const int n = problem.num_variables();
  if (points_->dimension() != n) {
    throw InvalidProblemError(name_ + ": points have " + std::to_string(points_->dimension()) +
                              " coordinates, the problem has " + std::to_string(n) + " variables");
  }
  const Eigen::VectorXd lb = problem.lower(), ub = problem.upper();
  const auto names = problem.variable_names();
  Eigen::VectorXd x(n);
  for (long long k = 0; k < points_->size(); ++k) {
    points_->Point(k, x);
    for (int i = 0; i < n; ++i) {
      if (!(x[i] >= lb[i] && x[i] <= ub[i])) {
        throw InvalidProblemError(name_ + ": point " + std::to_string(k) + " has '" + names[i] + "' = " +
                                  std::to_string(x[i]) + ", outside its bounds");
      }
    }
    if (k == 1000000) break;  // enough to catch a misdrawn set; grids are in bounds by construction
  }
  if (options.max_evaluations > 0 && points_->size() > options.max_evaluations) {
    throw InvalidProblemError(name_ + ": " + std::to_string(points_->size()) + " points exceed max_evaluations = " +
                              std::to_string(options.max_evaluations) + "; raise max_evaluations or use fewer points");
  }
}

SolveResult SamplingSolver::DoSolve(EvaluationContext& context) const {
  constexpr long long kBlock = 1024;
  const long long total = points_->size();
  std::vector<Eigen::VectorXd> block;
  for (long long start = 0; start < total && !context.stop(); start += kBlock) {
    block.assign(static_cast<std::size_t>(std::min(kBlock, total - start)), Eigen::VectorXd(points_->dimension()));
    for (std::size_t k = 0; k < block.size(); ++k) points_->Point(start + static_cast<long long>(k), block[k]);
    context.EvaluateBatch(block);
  }
  // Using the whole budget on the last point is still a completed set.
  const bool all = context.num_evaluations() == total;
  if (context.stop() && !(all && *context.stop() == Termination::kMaxEvaluations)) {
    return context.Finish(*context.stop(), context.stop_message());
  }
  return context.Finish(Termination::kAllPointsEvaluated, std::to_string(total) + " points");
}

}  // namespace rehabopt
