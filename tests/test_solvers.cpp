// Back-ends on golden problems with known optima, and the adapter's guarantees: checked
// input, budgets, failures and exceptions ending runs with their own messages.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <set>

#include "solvers/sampling.hpp"
#include "solvers/nlopt_solver.hpp"
#include "solvers/multistart.hpp"
#include "solvers/pareto.hpp"
#include "solvers/point_cache.hpp"
#include "solvers/registry.hpp"

namespace rehabopt {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// A problem from plain functions, for tests.
class FunctionProblem final : public OptimizationProblem {
 public:
  using Fn = std::function<void(std::span<const double>, PointValue&)>;
  FunctionProblem(Eigen::VectorXd lb, Eigen::VectorXd ub, Eigen::VectorXd x0, Fn fn,
                  Eigen::VectorXd cl = {}, Eigen::VectorXd cu = {}, bool maximize = false, int residuals = 0)
      : lb_(std::move(lb)), ub_(std::move(ub)), x0_(std::move(x0)), cl_(std::move(cl)), cu_(std::move(cu)),
        fn_(std::move(fn)), maximize_(maximize), residuals_(residuals) {}
  int num_residuals() const override { return residuals_; }
  std::vector<std::string> variable_names() const override {
    std::vector<std::string> n;
    for (int i = 0; i < lb_.size(); ++i) n.push_back(std::string(1, 'x') += std::to_string(i));
    return n;
  }
  Eigen::VectorXd lower() const override { return lb_; }
  Eigen::VectorXd upper() const override { return ub_; }
  Eigen::VectorXd initial() const override { return x0_; }
  Eigen::VectorXd constraint_lower() const override { return cl_; }
  Eigen::VectorXd constraint_upper() const override { return cu_; }
  bool maximize() const override { return maximize_; }
  bool thread_safe() const override { return true; }
  void Evaluate(std::span<const double> x, PointValue& v) const override { fn_(x, v); }

 private:
  Eigen::VectorXd lb_, ub_, x0_, cl_, cu_;
  Fn fn_;
  bool maximize_;
  int residuals_;
};


Eigen::VectorXd V(std::initializer_list<double> v) {
  Eigen::VectorXd r(v.size());
  int i = 0;
  for (double x : v) r[i++] = x;
  return r;
}

FunctionProblem Rosenbrock() {
  return {V({-2, -2}), V({2, 2}), V({-1.2, 1}), [](std::span<const double> x, PointValue& v) {
            v.objective = 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2);
          }};
}

// Least squares: fit y = a exp(b t) to exact data from (a, b) = (2, 0.3): optimum 0.
FunctionProblem ExponentialFit() {
  return {V({0, 0}), V({5, 1}), V({1, 0.1}),
          [](std::span<const double> x, PointValue& v) {
            v.residuals.clear();
            v.objective = 0;
            for (int t = 0; t < 10; ++t) {
              v.residuals.push_back(x[0] * std::exp(x[1] * t) - 2 * std::exp(0.3 * t));
              v.objective += v.residuals.back() * v.residuals.back();
            }
          },
          {}, {}, false, 10};
}

// Hock-Schittkowski 71: f* = 17.0140173 at (1, 4.743, 3.8211, 1.3794).
FunctionProblem Hs71() {
  return {V({1, 1, 1, 1}), V({5, 5, 5, 5}), V({1, 5, 5, 1}),
          [](std::span<const double> x, PointValue& v) {
            v.objective = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
            v.constraints = {x[0] * x[1] * x[2] * x[3], x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]};
          },
          V({25, 40}), V({kInf, 40})};
}

// max x + y on the unit circle x^2 + y^2 = 1: optimum sqrt(2) at (1, 1)/sqrt(2).
FunctionProblem CircleEquality() {
  return {V({-2, -2}), V({2, 2}), V({0.5, -0.5}),
          [](std::span<const double> x, PointValue& v) {
            v.objective = x[0] + x[1];
            v.constraints = {x[0] * x[0] + x[1] * x[1]};
          },
          V({1}), V({1}), /*maximize=*/true};
}

SolveResult SolveWith(const std::string& backend, const OptimizationProblem& p, SolverOptions o = SolverOptions()) {
  return MakeSolver(backend)->Solve(p, o);
}

struct Golden {
  std::string backend;
  double tolerance;  // on the objective
  int max_evaluations;
};

// Solves p with g's back-end and checks the objective against `optimum`.
SolveResult SolveGolden(const OptimizationProblem& p, const Golden& g, double optimum, SolverOptions o = SolverOptions()) {
  o.max_evaluations = g.max_evaluations;
  const SolveResult r = SolveWith(g.backend, p, o);
  EXPECT_TRUE(r.has_best()) << g.backend;
  if (!r.has_best()) return r;
  EXPECT_FALSE(IsFailure(r.termination)) << r.BriefReport();
  EXPECT_NEAR(r.best().value.objective, optimum, g.tolerance) << r.BriefReport();
  EXPECT_LE(r.num_evaluations, g.max_evaluations) << g.backend;
  return r;
}

TEST(Solvers, RosenbrockEachBackend) {
  const FunctionProblem p = Rosenbrock();
  for (const Golden& g : {Golden{"nlopt:LN_COBYLA", 1e-5, 20000}, Golden{"nlopt:LN_BOBYQA", 1e-8, 5000},
                          Golden{"nlopt:LN_SBPLX", 1e-8, 20000}, Golden{"nlopt:LD_SLSQP", 1e-8, 5000},
                          Golden{"nlopt:LD_MMA", 1e-5, 20000}, Golden{"nlopt:LD_LBFGS", 1e-8, 5000},
                          Golden{"nlopt:GN_DIRECT_L", 1e-3, 20000}, Golden{"ipopt", 1e-8, 5000}}) {
    SolverOptions o;
    o.xtol_rel = 1e-12;
    SolveGolden(p, g, 0.0, o);
  }
}

TEST(Solvers, Hs71EachConstrainedBackend) {
  const FunctionProblem p = Hs71();
  for (const Golden& g : {Golden{"nlopt:LN_COBYLA", 1e-5, 20000}, Golden{"nlopt:LD_SLSQP", 1e-6, 5000},
                          Golden{"nlopt:GN_ISRES", 0.2, 100000},  // ISRES: within ~1 %
                          Golden{"ipopt", 1e-6, 5000}}) {
    SolverOptions o;
    o.xtol_rel = 1e-10;
    o.constraint_tolerance = 1e-6;
    const SolveResult r = SolveGolden(p, g, 17.0140173, o);
    ASSERT_TRUE(r.has_best());
    EXPECT_TRUE(r.best().feasible) << r.BriefReport();
  }
}

TEST(Solvers, NloptFamiliesWithALocalOptimiser) {
  SolverOptions o;
  o.max_evaluations = 50000;
  o.xtol_rel = 1e-10;
  o.constraint_tolerance = 1e-6;
  o.backend_options = {{"local_algorithm", std::string("LN_BOBYQA")}, {"local_xtol_rel", 1e-10}};
  const SolveResult auglag = SolveWith("nlopt:AUGLAG", Hs71(), o);
  ASSERT_TRUE(auglag.has_best());
  EXPECT_TRUE(auglag.best().feasible) << auglag.BriefReport();
  EXPECT_NEAR(auglag.best().value.objective, 17.0140173, 1e-4) << auglag.BriefReport();
  o.max_evaluations = 5000;
  const SolveResult mlsl = SolveWith("nlopt:G_MLSL_LDS", Rosenbrock(), o);
  EXPECT_NEAR(mlsl.best().value.objective, 0.0, 1e-8) << mlsl.BriefReport();
  o.backend_options = {};
  EXPECT_THROW(SolveWith("nlopt:AUGLAG", Hs71(), o), InvalidProblemError);  // no local_algorithm
  o.backend_options = {{"local_algorithm", std::string("GN_ISRES")}};
  EXPECT_THROW(SolveWith("nlopt:AUGLAG", Hs71(), o), InvalidProblemError);  // not a local method
  o.backend_options = {{"population", std::int64_t{50}}};
  EXPECT_NO_THROW(SolveWith("nlopt:GN_ISRES", Hs71(), o));
  EXPECT_THROW(SolveWith("nlopt:LN_COBYLA", Hs71(), o), InvalidProblemError);
}

// max_evaluations counts what the record gets. Once its population has collapsed, ISRES
// asks for the designs it just had again and again; counted against NLopt's own budget,
// those requests once ended the run far short of what was asked (the GH joint's study:
// 362,726 evaluations of 1,000,000).
TEST(Solvers, TheBudgetCountsTheRecordedEvaluations) {
  SolverOptions o;
  o.max_evaluations = 100000;
  o.xtol_rel = 0;  // the budget alone ends it
  const SolveResult r = SolveWith("nlopt:GN_ISRES", CircleEquality(), o);
  EXPECT_EQ(r.termination, Termination::kMaxEvaluations) << r.BriefReport();
  EXPECT_EQ(r.num_evaluations, 100000);
  EXPECT_EQ(r.history.size(), 100000u);
  EXPECT_EQ(r.message, "max_evaluations = 100000");
}

// A back-end that only asks for the design it has is stopped: its requests cost no
// evaluation, so no budget would end it.
TEST(Solvers, ABackendAskingForOneDesignForeverIsStopped) {
  const FunctionProblem p = Rosenbrock();
  SolverOptions o;
  EvaluationContext context(p, o, {});
  PointCache cache(context);
  const double x[2] = {0.5, 0.5};
  long long answered = 0;
  while (cache.At(x, 2, false) && answered <= PointCache::kMaxRepeats) ++answered;
  EXPECT_EQ(answered, PointCache::kMaxRepeats);  // the first request and kMaxRepeats - 1 repeats
  EXPECT_TRUE(cache.stuck());
  EXPECT_TRUE(cache.must_stop());
  EXPECT_EQ(context.num_evaluations(), 1);
}

TEST(Solvers, EqualityConstraintAndMaximisation) {
  const FunctionProblem p = CircleEquality();
  for (const std::string backend : {"nlopt:LN_COBYLA", "nlopt:LD_SLSQP", "ipopt"}) {
    SolverOptions o;
    o.xtol_rel = 1e-12;
    o.constraint_tolerance = 1e-7;
    const SolveResult r = SolveWith(backend, p, o);
    ASSERT_TRUE(r.has_best()) << backend;
    EXPECT_TRUE(r.best().feasible) << r.BriefReport();
    EXPECT_NEAR(r.best().value.objective, std::sqrt(2.0), 1e-6) << r.BriefReport();
  }
}

TEST(Solvers, LeastSquaresFitEachBackend) {
  const FunctionProblem p = ExponentialFit();
  for (const Golden& g : {Golden{"ceres", 1e-16, 2000}, Golden{"ipopt", 1e-10, 5000}, Golden{"nlopt:LD_SLSQP", 1e-10, 5000},
                          Golden{"nlopt:LN_BOBYQA", 1e-10, 5000}}) {
    SolverOptions o;
    o.xtol_rel = 1e-12;
    const SolveResult r = SolveGolden(p, g, 0.0, o);
    ASSERT_TRUE(r.has_best());
    EXPECT_NEAR(r.best().x[0], 2.0, 1e-4) << r.BriefReport();
    EXPECT_NEAR(r.best().x[1], 0.3, 1e-5) << r.BriefReport();
  }
}

TEST(Solvers, CeresEndsOnAnExceptionAndStepsBackFromFailures) {
  int calls = 0;
  const FunctionProblem fit = ExponentialFit();
  const FunctionProblem throws(fit.lower(), fit.upper(), fit.initial(),
                               [&](std::span<const double> x, PointValue& v) {
                                 if (++calls == 4) throw std::runtime_error("model blew up at call 4");
                                 fit.Evaluate(x, v);
                               },
                               {}, {}, false, 10);
  const SolveResult r = SolveWith("ceres", throws);
  EXPECT_EQ(r.termination, Termination::kEvaluatorError);
  EXPECT_EQ(r.message, "model blew up at call 4");
  EXPECT_EQ(r.num_evaluations, 4);
  // Undefined for b > 0.32: the fit (b = 0.3) is still reached when failures are skipped.
  const FunctionProblem partial(fit.lower(), fit.upper(), V({1, 0.31}),
                                [&](std::span<const double> x, PointValue& v) {
                                  if (x[1] > 0.32) {
                                    v.status = EvalStatus::Failure("b out of range");
                                    return;
                                  }
                                  fit.Evaluate(x, v);
                                },
                                {}, {}, false, 10);
  SolverOptions o;
  o.on_failure = SolverOptions::OnFailure::kSkip;
  const SolveResult skipped = SolveWith("ceres", partial, o);
  EXPECT_NEAR(skipped.best().x[1], 0.3, 1e-6) << skipped.BriefReport();
}

TEST(Solvers, CeresRefusesWhatIsNotLeastSquares) {
  try {
    SolveWith("ceres", Hs71());
    FAIL();
  } catch (const InvalidProblemError& e) {
    EXPECT_NE(std::string(e.what()).find("unsupported: use ipopt or nlopt:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SolveWith("ceres", Rosenbrock()), InvalidProblemError);  // no residuals
  SolverOptions o;
  o.backend_options["max_num_iterations"] = std::int64_t{2};
  const SolveResult r = SolveWith("ceres", ExponentialFit(), o);
  EXPECT_EQ(r.termination, Termination::kMaxIterations) << r.BriefReport();
  o.backend_options["linear_solver"] = std::string("DENSE_QR");
  EXPECT_THROW(SolveWith("ceres", ExponentialFit(), o), InvalidProblemError);
}

TEST(Solvers, GridFindsTheBestNodeAndKeepsNodeOrder) {
  // HS71 with its equality relaxed to sum x^2 <= 40 (a grid cannot meet an equality).
  const FunctionProblem hs71 = Hs71();
  const FunctionProblem p(hs71.lower(), hs71.upper(), hs71.initial(),
                          [&](std::span<const double> x, PointValue& v) { hs71.Evaluate(x, v); },
                          V({25, -kInf}), V({kInf, 40}));
  std::vector<std::vector<double>> axes(4, GridAxis(1, 5, 0.5));
  SolverOptions o;
  o.max_evaluations = 0;
  o.constraint_tolerance = 0;
  const SolveResult r = SamplingSolver("grid", GridPoints(axes)).Solve(p, o);
  EXPECT_EQ(r.termination, Termination::kAllPointsEvaluated);
  ASSERT_EQ(r.num_evaluations, 9 * 9 * 9 * 9);
  // Brute force over the same nodes, independently of the solver.
  double best = kInf;
  int k = 0;
  for (double a : axes[0])
    for (double b : axes[1])
      for (double c : axes[2])
        for (double d : axes[3]) {
          EXPECT_EQ(r.history[k].x, (std::vector<double>{a, b, c, d}));
          ++k;
          const double prod = a * b * c * d, sq = a * a + b * b + c * c + d * d;
          if (prod >= 25 && sq <= 40) best = std::min(best, a * d * (a + b + c) + c);
        }
  ASSERT_TRUE(r.best().feasible);
  EXPECT_EQ(r.best().value.objective, best);
}

TEST(Solvers, GridIsTheSameWithOneThreadOrTwo) {
  const FunctionProblem p = Rosenbrock();
  const SamplingSolver grid("grid", GridPoints({GridAxis(-2, 2, 0.01), GridAxis(-2, 2, 0.01)}));
  SolverOptions o;
  o.max_evaluations = 0;
  SolveResult one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = grid.Solve(p, o);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = grid.Solve(p, o);
  }
  ASSERT_EQ(one.num_evaluations, two.num_evaluations);
  EXPECT_EQ(one.best_index, two.best_index);
  for (int i = 0; i < one.num_evaluations; ++i) ASSERT_EQ(one.history[i].value.objective, two.history[i].value.objective);
}

TEST(Solvers, GridAxisIncludesBothBoundsAndRejectsBadSteps) {
  EXPECT_EQ(GridAxis(0, 90, 1).size(), 91u);
  const auto a = GridAxis(0, 1, 0.3);
  EXPECT_EQ(a, (std::vector<double>{0, 0.3, 0.6, 0.8999999999999999, 1}));
  // A step wider than the axis: the lower and the upper bound (the upper bound is always a node).
  EXPECT_EQ(GridAxis(0, 1.5707963267948966, 1e12), (std::vector<double>{0, 1.5707963267948966}));
  EXPECT_EQ(GridAxis(0, 1, 1.0 + 1e-12), (std::vector<double>{0, 1}));
  EXPECT_EQ(GridAxis(2, 2, 1e12), (std::vector<double>{2}));
  EXPECT_EQ(GridAxis(0, 1, 1), (std::vector<double>{0, 1}));
  EXPECT_THROW(GridAxis(0, 1, 0), InvalidProblemError);
  EXPECT_THROW(GridAxis(0, 1, -0.1), InvalidProblemError);
  EXPECT_THROW(GridAxis(0, 1, std::nan("")), InvalidProblemError);
}

TEST(Solvers, StochasticBackendIsRepeatableForASeed) {
  const FunctionProblem p = Hs71();
  SolverOptions o;
  o.max_evaluations = 3000;
  o.seed = 42;
  const SolveResult a = SolveWith("nlopt:GN_ISRES", p, o), b = SolveWith("nlopt:GN_ISRES", p, o);
  ASSERT_EQ(a.num_evaluations, b.num_evaluations);
  EXPECT_EQ(a.best().x, b.best().x);
}

TEST(Solvers, BudgetCountsFiniteDifferenceProbes) {
  const FunctionProblem p = Rosenbrock();
  SolverOptions o;
  o.max_evaluations = 37;
  o.xtol_rel = 0;
  const SolveResult r = SolveWith("nlopt:LD_SLSQP", p, o);
  EXPECT_EQ(r.termination, Termination::kMaxEvaluations);
  EXPECT_EQ(r.num_evaluations, 37);
  const int probes = static_cast<int>(std::count_if(r.history.begin(), r.history.end(),
                                                    [](const Evaluation& e) { return e.for_gradient; }));
  EXPECT_GT(probes, 0);
}

TEST(Solvers, ExceptionInsideNloptEndsTheRunWithItsMessage) {
  int calls = 0;
  const FunctionProblem p(V({-1, -1}), V({1, 1}), V({0.5, 0.5}), [&](std::span<const double> x, PointValue& v) {
    if (++calls == 5) throw std::runtime_error("model blew up at call 5");
    v.objective = x[0] * x[0] + x[1] * x[1];
  });
  for (const std::string backend : {"nlopt:LN_COBYLA", "nlopt:LD_SLSQP", "nlopt:GN_DIRECT_L", "ipopt"}) {  // ceres: below
    calls = 0;
    SolverOptions o;
    o.max_evaluations = 1000;
    const SolveResult r = SolveWith(backend, p, o);
    EXPECT_EQ(r.termination, Termination::kEvaluatorError) << backend;
    EXPECT_EQ(r.message, "model blew up at call 5") << backend;
    ASSERT_EQ(r.num_evaluations, 5) << backend;
    EXPECT_FALSE(r.history.back().value.status.ok());
    EXPECT_TRUE(r.has_best());  // the four good evaluations are kept
  }
}

TEST(Solvers, FailureStatusAbortsOrIsSkipped) {
  // Fails on the left half of the box.
  const FunctionProblem p(V({-1, -1}), V({1, 1}), V({0.5, 0.5}), [](std::span<const double> x, PointValue& v) {
    if (x[0] < 0) {
      v.status = EvalStatus::Failure("left half is out of reach");
      return;
    }
    v.objective = (x[0] - 0.2) * (x[0] - 0.2) + x[1] * x[1];
  });
  SolverOptions o;
  const SolveResult cobyla = SolveWith("nlopt:LN_COBYLA", p, o);
  if (cobyla.termination == Termination::kEvaluationFailed) {
    EXPECT_EQ(cobyla.message, "left half is out of reach");
  } else {
    EXPECT_NEAR(cobyla.best().value.objective, 0.0, 1e-6);  // never stepped left
  }
  const SamplingSolver grid("grid", GridPoints({GridAxis(-1, 1, 0.1), GridAxis(-1, 1, 0.1)}));
  const SolveResult aborted = grid.Solve(p, o);
  EXPECT_EQ(aborted.termination, Termination::kEvaluationFailed);
  EXPECT_EQ(aborted.num_evaluations, 1);  // the very first node is on the left
  o.on_failure = SolverOptions::OnFailure::kSkip;
  const SolveResult skipped = grid.Solve(p, o);
  EXPECT_EQ(skipped.termination, Termination::kAllPointsEvaluated);
  EXPECT_EQ(skipped.num_evaluations, 21 * 21);
  EXPECT_NEAR(skipped.best().value.objective, 0.0, 1e-12);
  EXPECT_THROW(MakeSolver("nlopt:LN_COBYLA")->Solve(p, o), InvalidProblemError);
}

// Ipopt: a failure status is Ipopt's "evaluation failed", which makes it cut the step
// back (skip), or ends the run (abort).
TEST(Solvers, IpoptCutsBackOnFailedEvaluations) {
  // min (x - 3)^2 + (y - 1)^2 on [-5, 5]^2, undefined (failure) where x + y > 4.5: the
  // optimum (3, 1) is inside the defined region, but a full Newton-like step overshoots.
  const FunctionProblem p(V({-5, -5}), V({5, 5}), V({-4, -4}), [](std::span<const double> x, PointValue& v) {
    if (x[0] + x[1] > 4.5) {
      v.status = EvalStatus::Failure("undefined beyond x + y = 4.5");
      return;
    }
    v.objective = (x[0] - 3) * (x[0] - 3) + (x[1] - 1) * (x[1] - 1);
  });
  SolverOptions o;
  o.on_failure = SolverOptions::OnFailure::kSkip;
  const SolveResult skipped = SolveWith("ipopt", p, o);
  EXPECT_EQ(skipped.termination, Termination::kConverged) << skipped.BriefReport();
  EXPECT_NEAR(skipped.best().value.objective, 0.0, 1e-8) << skipped.BriefReport();
  o.on_failure = SolverOptions::OnFailure::kAbort;
  const SolveResult aborted = SolveWith("ipopt", p, o);
  const bool failed_somewhere = std::any_of(skipped.history.begin(), skipped.history.end(),
                                            [](const Evaluation& e) { return !e.value.status.ok(); });
  ASSERT_TRUE(failed_somewhere) << "the test problem must make Ipopt step into the undefined region";
  EXPECT_EQ(aborted.termination, Termination::kEvaluationFailed);
  EXPECT_EQ(aborted.message, "undefined beyond x + y = 4.5");
}

TEST(Solvers, IpoptOptionsAreChecked) {
  const FunctionProblem p = Rosenbrock();
  SolverOptions o;
  o.backend_options["tol"] = 1e-10;
  o.backend_options["max_iter"] = std::int64_t{3};
  const SolveResult r = SolveWith("ipopt", p, o);
  EXPECT_EQ(r.termination, Termination::kMaxIterations) << r.BriefReport();
  EXPECT_EQ(r.message, "Ipopt: Maximum_Iterations_Exceeded");
  o.backend_options["no_such_option"] = 1.0;
  EXPECT_THROW(SolveWith("ipopt", p, o), InvalidProblemError);
  EXPECT_NE(CheckBackendOptions("ipopt", {{"tol", -1.0}}), "");
  EXPECT_EQ(CheckBackendOptions("ipopt", {{"tol", 1e-9}, {"mu_strategy", std::string("adaptive")}}), "");
  EXPECT_NE(CheckBackendOptions("nlopt:LN_COBYLA", {{"tol", 1e-9}}), "");
}

// Integer options are checked at the width the back-end takes them: 2^32 + 1 cast to int or
// unsigned would run as 1. Options that end the process or fail only when run are refused.
TEST(Solvers, BackendOptionsThatWouldKillOrChangeARunAreRefused) {
  const std::int64_t wide = (std::int64_t{1} << 32) + 1;
  const auto refused = [](const std::string& backend, const std::string& key, SolverOptions::OptionValue v,
                          const std::string& text) {
    std::map<std::string, SolverOptions::OptionValue> o{{key, v}};
    if (backend == "nlopt:AUGLAG" && key != "local_algorithm") o["local_algorithm"] = std::string("LN_COBYLA");
    const std::string why = CheckBackendOptions(backend, o);
    EXPECT_NE(why.find(text), std::string::npos) << backend << " " << key << ": '" << why << "'";
  };
  refused("ipopt", "max_iter", wide, "does not accept option 'max_iter'");
  refused("ceres", "max_num_iterations", wide, "max_num_iterations must be an integer from 0 to 2147483647");
  refused("nlopt:GN_ISRES", "population", wide, "population must be an integer from 0 to 100000");
  refused("nlopt:GN_ISRES", "population", std::int64_t{2147483647}, "from 0 to 100000");
  refused("nlopt:AUGLAG", "local_max_evaluations", wide, "from 0 to 2147483647");
  refused("ipopt", "nlp_scaling_method", std::string("equilibration-based"), "needs an HSL routine");
  refused("ipopt", "linear_system_scaling", std::string("mc19"), "needs an HSL routine");
  refused("ipopt", "warm_start_init_point", std::string("yes"), "multipliers of an earlier solve");
  // What stays accepted at its limits.
  EXPECT_EQ(CheckBackendOptions("ipopt", {{"max_iter", std::int64_t{2147483647}}}), "");
  EXPECT_EQ(CheckBackendOptions("ipopt", {{"nlp_scaling_method", std::string("gradient-based")}}), "");
  EXPECT_EQ(CheckBackendOptions("nlopt:GN_ISRES", {{"population", std::int64_t{100000}}}), "");
  EXPECT_EQ(CheckBackendOptions("ceres", {{"max_num_iterations", std::int64_t{2147483647}}}), "");
}

TEST(Solvers, InvalidInputIsRejectedBeforeAnyEvaluation) {
  int calls = 0;
  auto fn = [&](std::span<const double>, PointValue&) { ++calls; };
  auto expect_rejected = [&](const OptimizationProblem& p, const std::string& backend, const std::string& text,
                             SolverOptions o = {}) {
    try {
      SolveWith(backend, p, o);
      ADD_FAILURE() << "expected rejection: " << text;
    } catch (const InvalidProblemError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_rejected(FunctionProblem(V({1}), V({0}), V({0.5}), fn), "nlopt:LN_COBYLA", "lower bound");
  expect_rejected(FunctionProblem(V({0}), V({1}), V({2}), fn), "nlopt:LN_COBYLA", "outside");
  expect_rejected(FunctionProblem(V({0}), V({std::nan("")}), V({0}), fn), "nlopt:LN_COBYLA", "NaN");
  expect_rejected(FunctionProblem(V({0}), V({1}), V({0.5}), fn, V({0}), V({1})), "nlopt:LN_BOBYQA",
                  "inequality constraint");
  expect_rejected(FunctionProblem(V({0}), V({1}), V({0.5}), fn, V({1}), V({1})), "nlopt:LD_MMA",
                  "equality constraint");
  expect_rejected(FunctionProblem(V({0}), V({kInf}), V({0.5}), fn), "nlopt:GN_DIRECT_L", "finite bounds");
  SolverOptions unlimited;
  unlimited.max_evaluations = 0;
  expect_rejected(FunctionProblem(V({0}), V({1}), V({0.5}), fn), "nlopt:GN_ISRES", "budget", unlimited);
  SolverOptions bad;
  bad.xtol_rel = -1;
  expect_rejected(FunctionProblem(V({0}), V({1}), V({0.5}), fn), "nlopt:LN_COBYLA", "xtol_rel", bad);
  EXPECT_EQ(calls, 0);
}

TEST(Solvers, RegistryNamesUnknownAndUnavailableBackends) {
  EXPECT_THROW(MakeSolver("nlopt:LN_NOPE"), UnknownBackendError);
  try {
    MakeSolver("simplex");
  } catch (const UnknownBackendError& e) {
    EXPECT_NE(std::string(e.what()).find("nlopt:LN_COBYLA"), std::string::npos);
  }
}

TEST(Solvers, TerminationTextsAreDistinct) {
  std::set<std::string_view> names;
  for (int t = 0; t <= static_cast<int>(Termination::kSolverFailure); ++t) {
    names.insert(TerminationName(static_cast<Termination>(t)));
    EXPECT_NE(TerminationText(static_cast<Termination>(t)), "?");
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(Termination::kSolverFailure) + 1);
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt {
namespace {

// Every variable's range split into n equal strata holds exactly one point of each set.
void ExpectStratified(const PointSet& s, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub) {
  const long long n = s.size();
  Eigen::VectorXd x(s.dimension());
  for (int d = 0; d < s.dimension(); ++d) {
    std::vector<int> count(n, 0);
    for (long long k = 0; k < n; ++k) {
      s.Point(k, x);
      ASSERT_GE(x[d], lb[d]);
      ASSERT_LT(x[d], ub[d]);
      ++count[static_cast<long long>((x[d] - lb[d]) / (ub[d] - lb[d]) * n)];
    }
    for (long long j = 0; j < n; ++j) EXPECT_EQ(count[j], 1) << "dimension " << d << " stratum " << j;
  }
}

// The region measure of a grid on regions of known area: a disk of radius 0.6 in [-1, 1]^2
// (area 0.36 pi) and a box [-0.45, 0.3] x [-0.7, 0.55] (0.9375), on grids from 11 to 321
// nodes per axis and with an uneven last step. The trapezoid estimate is within its stated
// uncertainty, the uncertainty shrinks like the spacing, and the old estimate (box x
// feasible share, both bounds as nodes) is biased low by about (n - 1)/n per axis.
TEST(Sampling, GridRegionMeasureIsWithinItsUncertaintyOfKnownAreas) {
  const double pi = std::acos(-1.0);
  struct Region {
    double area;
    std::function<bool(double, double)> inside;
  };
  const Region regions[] = {{0.36 * pi, [](double x, double y) { return x * x + y * y <= 0.36; }},
                            {0.75 * 1.25, [](double x, double y) { return x >= -0.45 && x <= 0.3 && y >= -0.7 && y <= 0.55; }}};
  for (const Region& region : regions) {
    double previous_uncertainty = INFINITY;
    for (int n : {11, 41, 161, 321}) {
      const std::vector<double> axis = GridAxis(-1.0, 1.0, 2.0 / (n - 1));
      const std::vector<double> uneven = GridAxis(-1.0, 1.0, 2.0 / (n - 1.5));  // last step shorter
      for (const auto& axes : {std::vector<std::vector<double>>{axis, axis}, {axis, uneven}}) {
        std::vector<char> inside;
        for (double x : axes[0]) {
          for (double y : axes[1]) inside.push_back(region.inside(x, y) ? 1 : 0);
        }
        const GridMeasure m = MeasureOnGrid(axes, inside);
        EXPECT_LE(std::abs(m.measure - region.area), m.uncertainty) << n << ": " << m.measure << " +- " << m.uncertainty;
        EXPECT_LT(m.uncertainty, 10.0 / n);  // about perimeter x spacing
      }
      const std::vector<std::vector<double>> square{axis, axis};
      std::vector<char> inside;
      for (double x : axis) {
        for (double y : axis) inside.push_back(region.inside(x, y) ? 1 : 0);
      }
      const GridMeasure m = MeasureOnGrid(square, inside);
      EXPECT_LT(m.uncertainty, previous_uncertainty);
      previous_uncertainty = m.uncertainty;
      // The region lies inside the box, so every node in it weighs h^2.
      const double old_estimate = 4.0 * std::count(inside.begin(), inside.end(), 1) / static_cast<double>(inside.size());
      EXPECT_NEAR(old_estimate / m.measure, std::pow((n - 1.0) / n, 2), 1e-12);
    }
  }
  // An axis of one node weighs 1: the measure of the other axes. Nodes 0 and 0.5 inside, 1
  // outside: the trapezoid rule says 0.25 + 0.5, give or take half the two boundary nodes.
  const GridMeasure line = MeasureOnGrid({{0.5}, {0.0, 0.5, 1.0}}, {1, 1, 0});
  EXPECT_DOUBLE_EQ(line.measure, 0.75);
  EXPECT_DOUBLE_EQ(line.uncertainty, 0.5 * (0.5 + 0.25));
}

TEST(Sampling, LatinHypercubeIsStratifiedAndSeeded) {
  const Eigen::VectorXd lb = V({-1, 0, 10}), ub = V({1, 5, 20});
  const auto a = LatinHypercube(lb, ub, 64, 3), b = LatinHypercube(lb, ub, 64, 3), c = LatinHypercube(lb, ub, 64, 4);
  ExpectStratified(*a, lb, ub);
  Eigen::VectorXd xa(3), xb(3), xc(3);
  a->Point(17, xa), b->Point(17, xb), c->Point(17, xc);
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
}

TEST(Sampling, SobolIsTheKnownSequenceAndStaysStratifiedWhenShifted) {
  const Eigen::VectorXd lb = V({0, 0}), ub = V({1, 1});
  const auto s = Sobol(lb, ub, 8, 0, /*scramble=*/false);
  // Sobol's sequence (Gray-code order): dimension 1 is van der Corput's.
  const double d1[] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double d2[] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  Eigen::VectorXd x(2);
  for (int k = 0; k < 8; ++k) {
    s->Point(k, x);
    EXPECT_EQ(x[0], d1[k]) << k;
    EXPECT_EQ(x[1], d2[k]) << k;
  }
  const Eigen::VectorXd lb5 = V({0, 0, 0, 0, 0}), ub5 = V({2, 2, 2, 2, 2});
  ExpectStratified(*Sobol(lb5, ub5, 256, 0, false), lb5, ub5);
  ExpectStratified(*Sobol(lb5, ub5, 256, 9, true), lb5, ub5);
  Eigen::VectorXd y(5), z(5);
  Sobol(lb5, ub5, 4, 9, true)->Point(3, y);
  Sobol(lb5, ub5, 4, 10, true)->Point(3, z);
  EXPECT_NE(y, z);
}

TEST(Sampling, SampledRunsFindTheBestOfTheirPoints) {
  const FunctionProblem p = Rosenbrock();
  const auto points = Sobol(p.lower(), p.upper(), 512, 1, true);
  double best = INFINITY;
  Eigen::VectorXd x(2);
  for (long long k = 0; k < points->size(); ++k) {
    points->Point(k, x);
    PointValue v;
    p.Evaluate({x.data(), 2}, v);
    best = std::min(best, v.objective);
  }
  SolverOptions o;
  const SolveResult r = SamplingSolver("sobol", Sobol(p.lower(), p.upper(), 512, 1, true)).Solve(p, o);
  EXPECT_EQ(r.termination, Termination::kAllPointsEvaluated);
  EXPECT_EQ(r.num_evaluations, 512);
  EXPECT_EQ(r.best().value.objective, best);
  Eigen::MatrixXd outside(1, 2);
  outside << 3, 0;
  EXPECT_THROW(SamplingSolver("points", ListPoints(outside)).Solve(p, o), InvalidProblemError);
}

}  // namespace
}  // namespace rehabopt


namespace rehabopt {
namespace {

// Himmelblau's function: four minima of value 0, at (3, 2), (-2.805118, 3.131313),
// (-3.779310, -3.283186) and (3.584428, -1.848127).
FunctionProblem Himmelblau() {
  return {V({-5, -5}), V({5, 5}), V({0, 0}), [](std::span<const double> x, PointValue& v) {
            v.objective = std::pow(x[0] * x[0] + x[1] - 11, 2) + std::pow(x[0] + x[1] * x[1] - 7, 2);
          }};
}

TEST(MultiStart, FindsEveryMinimumOnceAndKeepsEveryStart) {
  const FunctionProblem p = Himmelblau();
  SolverOptions o;
  o.xtol_rel = 1e-12;
  o.max_evaluations = 32 * 500;
  const MultiStartSolver ms(MakeSolver("nlopt:LN_BOBYQA"), Sobol(p.lower(), p.upper(), 32, 5, true), 1e-4);
  const SolveResult r = ms.Solve(p, o);
  EXPECT_EQ(r.termination, Termination::kConverged) << r.BriefReport();
  ASSERT_EQ(r.local_runs.size(), 32u);
  ASSERT_EQ(r.optima.size(), 4u) << r.message;
  const double known[4][2] = {{3, 2}, {-2.805118, 3.131313}, {-3.779310, -3.283186}, {3.584428, -1.848127}};
  int starts = 0;
  for (const auto& o : r.optima) {
    const Evaluation& e = r.history[o.best_index];
    EXPECT_NEAR(e.value.objective, 0.0, 1e-10);
    double nearest = INFINITY;
    for (const auto& k : known) nearest = std::min(nearest, std::hypot(e.x[0] - k[0], e.x[1] - k[1]));
    EXPECT_LT(nearest, 1e-5);
    starts += static_cast<int>(o.starts.size());
  }
  EXPECT_EQ(starts, 32);
  int total = 0;
  for (const auto& lr : r.local_runs) total += lr.evaluations;
  EXPECT_EQ(total, r.num_evaluations);
  EXPECT_EQ(r.history.back().start, 31);
}

TEST(MultiStart, SameResultWithOneThreadOrTwo) {
  const FunctionProblem p = Himmelblau();
  SolverOptions o;
  o.max_evaluations = 16 * 300;
  auto run = [&](int threads) {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, threads);
    return MultiStartSolver(MakeSolver("nlopt:LN_COBYLA"), LatinHypercube(p.lower(), p.upper(), 16, 2), 1e-4)
        .Solve(p, o);
  };
  const SolveResult one = run(1), two = run(2);
  ASSERT_EQ(one.num_evaluations, two.num_evaluations);
  for (int i = 0; i < one.num_evaluations; ++i) {
    ASSERT_EQ(one.history[i].x, two.history[i].x) << i;
    ASSERT_EQ(one.history[i].start, two.history[i].start) << i;
  }
  EXPECT_EQ(one.best_index, two.best_index);
}

TEST(MultiStart, AnEvaluatorErrorInOneStartIsReported) {
  const FunctionProblem p(V({-1}), V({1}), V({0}), [](std::span<const double> x, PointValue& v) {
    if (x[0] > 0.9) throw std::runtime_error("out of the model's range");
    v.objective = -x[0];
  });
  SolverOptions o;
  const SolveResult r =
      MultiStartSolver(MakeSolver("nlopt:LN_COBYLA"), LatinHypercube(p.lower(), p.upper(), 4, 1), 1e-4).Solve(p, o);
  EXPECT_EQ(r.termination, Termination::kEvaluatorError);
  EXPECT_NE(r.message.find("out of the model's range"), std::string::npos) << r.message;
  EXPECT_EQ(r.local_runs.size(), 4u);
}

}  // namespace
}  // namespace rehabopt


namespace rehabopt {
namespace {

TEST(Pareto, FilterAgreesWithBruteForce) {
  std::mt19937 rng(13);
  std::uniform_int_distribution<int> level(0, 6);  // coarse values: many ties
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 200, k = 2 + trial % 3;
    std::vector<std::vector<double>> f(n, std::vector<double>(k));
    std::vector<bool> feasible(n);
    for (int i = 0; i < n; ++i) {
      for (double& v : f[i]) v = level(rng);
      feasible[i] = level(rng) > 0;
    }
    std::vector<int> brute;  // feasible, not dominated, first of its equals
    for (int i = 0; i < n; ++i) {
      if (!feasible[i]) continue;
      bool keep = true;
      for (int j = 0; j < n && keep; ++j) {
        if (feasible[j] && (Dominates(f[j], f[i]) || (j < i && f[j] == f[i]))) keep = false;
      }
      if (keep) brute.push_back(i);
    }
    EXPECT_EQ(NonDominated(f, feasible), brute) << "trial " << trial;
  }
}

TEST(Pareto, SimplexWeightsCoverTheLattice) {
  const auto w2 = SimplexWeights(2, 4);
  ASSERT_EQ(w2.size(), 5u);
  EXPECT_EQ(w2[0], (std::vector<double>{1, 0}));
  EXPECT_EQ(w2[1], (std::vector<double>{0, 1}));
  const auto w3 = SimplexWeights(3, 4);
  EXPECT_EQ(w3.size(), 15u);  // C(4 + 2, 2)
  for (const auto& w : w3) EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 1.0, 1e-15);
}

// Failure policies. penalty: a derivative-free optimiser goes on past failed points with
// the penalty as their objective, and every failure is still recorded with its message.
TEST(Solvers, PenaltyLetsADerivativeFreeOptimiserPassUndefinedPoints) {
  // min (x + 0.4)^2 + (y + 0.4)^2 on [-1, 1]^2, where every 7th evaluation fails (a
  // simulation that crashes now and then).
  std::atomic<int> calls{0};
  const FunctionProblem p(V({-1, -1}), V({1, 1}), V({0.9, 0.9}), [&](std::span<const double> x, PointValue& v) {
    if (++calls % 7 == 0) {
      v.status = EvalStatus::Failure("crashed at call " + std::to_string(calls.load()));
      return;
    }
    v.objective = (x[0] + 0.4) * (x[0] + 0.4) + (x[1] + 0.4) * (x[1] + 0.4);
  });
  SolverOptions o;
  const SolveResult aborted = SolveWith("nlopt:LN_COBYLA", p, o);
  o.on_failure = SolverOptions::OnFailure::kPenalty;
  o.failure_penalty = 10.0;
  calls = 0;
  const SolveResult penalised = SolveWith("nlopt:LN_COBYLA", p, o);
  const auto failures = std::count_if(penalised.history.begin(), penalised.history.end(),
                                      [](const Evaluation& e) { return !e.value.status.ok(); });
  ASSERT_GT(failures, 0) << "the test problem must make COBYLA step into the undefined region";
  EXPECT_EQ(aborted.termination, Termination::kEvaluationFailed);
  EXPECT_EQ(aborted.message, "crashed at call 7");
  EXPECT_EQ(aborted.num_evaluations, 7);
  EXPECT_FALSE(IsFailure(penalised.termination)) << penalised.BriefReport();
  EXPECT_NEAR(penalised.best().x[0], -0.4, 1e-4) << penalised.BriefReport();
  EXPECT_NEAR(penalised.best().x[1], -0.4, 1e-4);
  for (const Evaluation& e : penalised.history) {
    if (!e.value.status.ok()) {
      EXPECT_EQ(e.value.status.message.rfind("crashed at call ", 0), 0u) << e.value.status.message;
      EXPECT_FALSE(e.feasible);
    }
  }
  // A penalty has no gradient: refused before anything is evaluated.
  EXPECT_THROW(SolveWith("nlopt:LD_SLSQP", p, o), InvalidProblemError);
}

// retries: a transient failure is evaluated again; a lasting one says how often it failed.
TEST(Solvers, RetriesEvaluateAFailedPointAgain) {
  std::mutex mutex;
  std::map<std::vector<double>, int> calls;
  const FunctionProblem flaky(V({0}), V({1}), V({0.5}), [&](std::span<const double> x, PointValue& v) {
    std::lock_guard lock(mutex);
    const int call = ++calls[std::vector<double>(x.begin(), x.end())];
    if (x[0] > 0.75) {
      v.status = EvalStatus::Failure("always fails here");
    } else if (call == 1) {
      throw std::runtime_error("transient: first try fails");
    }
    v.objective = x[0];
  });
  const SamplingSolver grid("grid", GridPoints({GridAxis(0, 1, 0.25)}));
  SolverOptions o;
  o.evaluation_retries = 2;
  o.on_failure = SolverOptions::OnFailure::kSkip;
  const SolveResult r = grid.Solve(flaky, o);
  ASSERT_EQ(r.num_evaluations, 5);
  for (const Evaluation& e : r.history) {
    if (e.x[0] > 0.75) {
      EXPECT_FALSE(e.value.status.ok());
      EXPECT_EQ(e.attempts, 3);
      EXPECT_EQ(e.value.status.message, "always fails here (failed 3 attempts)");
    } else {
      EXPECT_TRUE(e.value.status.ok()) << e.value.status.message;
      EXPECT_EQ(e.attempts, 2);
    }
  }
  // Without retries the exception is a failed evaluation under skip, recorded, not thrown.
  calls.clear();
  o.evaluation_retries = 0;
  const SolveResult once = grid.Solve(flaky, o);
  EXPECT_EQ(once.termination, Termination::kAllPointsEvaluated);
  for (const Evaluation& e : once.history) {
    EXPECT_FALSE(e.value.status.ok());
    if (e.x[0] <= 0.75) {
      EXPECT_EQ(e.value.status.message, "transient: first try fails");
    }
  }
  // Under abort the exception ends the run with its message.
  calls.clear();
  o.on_failure = SolverOptions::OnFailure::kAbort;
  const SolveResult aborted = grid.Solve(flaky, o);
  EXPECT_EQ(aborted.termination, Termination::kEvaluatorError);
  EXPECT_EQ(aborted.message, "transient: first try fails");
}

// An interrupt (Ctrl-C) ends a grid within the block in flight and an optimiser at its next
// evaluation; what was evaluated is kept.
TEST(Solvers, InterruptStopsRunsAndKeepsTheRecord) {
  std::atomic<int> calls{0};
  const FunctionProblem p(V({-1, -1}), V({1, 1}), V({0.5, 0.5}), [&](std::span<const double> x, PointValue& v) {
    if (++calls == 100) RequestInterrupt();
    v.objective = x[0] * x[0] + x[1] * x[1];
  });
  const SamplingSolver grid("grid", GridPoints({GridAxis(-1, 1, 0.01), GridAxis(-1, 1, 0.01)}));
  SolverOptions unlimited;
  unlimited.max_evaluations = 0;
  // One thread, so that the points run in order (concurrently, the record keeps the prefix
  // of the batch that had finished).
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  const SolveResult r = grid.Solve(p, unlimited);
  EXPECT_EQ(r.termination, Termination::kInterrupted);
  EXPECT_GE(r.num_evaluations, 99);
  EXPECT_LT(r.num_evaluations, 201 * 201);
  const SolveResult next = SolveWith("nlopt:LN_COBYLA", p);  // still requested: stops at once
  EXPECT_EQ(next.termination, Termination::kInterrupted);
  EXPECT_LE(next.num_evaluations, 1);
  ClearInterrupt();
  calls = 1000;
  const SolveResult cleared = SolveWith("nlopt:LN_COBYLA", p);
  EXPECT_FALSE(cleared.termination == Termination::kInterrupted) << cleared.BriefReport();
}

}  // namespace
}  // namespace rehabopt
