// pagmo's algorithms as back-ends: every one makes the evaluations its population and
// generations say, the same seed gives the same record on any thread count, constrained
// problems reach their known optimum, and NSGA-II / MOEA/D fronts lie on ZDT1-ZDT3's.
#include <gtest/gtest.h>

#include <pagmo/problems/zdt.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "solvers/pagmo_solver.hpp"
#include "solvers/pareto.hpp"
#include "solvers/registry.hpp"

namespace rehabopt {
namespace {
using Options = std::map<std::string, SolverOptions::OptionValue>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A problem of plain functions with any number of objectives: `fn` fills the objectives
// into value.outputs (the first is also value.objective) and the constraints.
class Problem final : public OptimizationProblem {
 public:
  using Fn = std::function<void(std::span<const double>, PointValue&)>;
  Problem(int n, double lo, double hi, int objectives, Fn fn, Eigen::VectorXd cl = {}, Eigen::VectorXd cu = {})
      : n_(n), lo_(lo), hi_(hi), objectives_(objectives), fn_(std::move(fn)), cl_(std::move(cl)), cu_(std::move(cu)) {}
  std::vector<std::string> variable_names() const override {
    std::vector<std::string> names;
    for (int i = 0; i < n_; ++i) names.push_back("x" + std::to_string(i));
    return names;
  }
  Eigen::VectorXd lower() const override { return Eigen::VectorXd::Constant(n_, lo_); }
  Eigen::VectorXd upper() const override { return Eigen::VectorXd::Constant(n_, hi_); }
  Eigen::VectorXd initial() const override { return Eigen::VectorXd::Constant(n_, 0.5 * (lo_ + hi_)); }
  Eigen::VectorXd constraint_lower() const override { return cl_; }
  Eigen::VectorXd constraint_upper() const override { return cu_; }
  bool thread_safe() const override { return true; }
  int num_objectives() const override { return objectives_; }
  std::vector<double> MinimisedObjectives(const PointValue& v) const override { return v.outputs; }
  void Evaluate(std::span<const double> x, PointValue& v) const override {
    fn_(x, v);
    v.objective = v.outputs.at(0);
  }

 private:
  int n_;
  double lo_, hi_;
  int objectives_;
  Fn fn_;
  Eigen::VectorXd cl_, cu_;
};

SolveResult SolveWith(const std::string& backend, const OptimizationProblem& p, Options backend_options,
                std::uint64_t seed = 7) {
  SolverOptions o;
  o.seed = seed;
  o.max_evaluations = 1000000;
  o.backend_options = std::move(backend_options);
  return MakeSolver(backend)->Solve(p, o);
}

Problem Sphere(int n) {
  return Problem(n, -1.0, 1.0, 1, [](std::span<const double> x, PointValue& v) {
    double f = 0;
    for (double xi : x) f += (xi - 0.3) * (xi - 0.3);
    v.outputs = {f};
  });
}

// Two objectives with a known front: (x0^2 + ..., (x0 - 1)^2 + ...) on [-1, 2]^n.
Problem Schaffer(int n) {
  return Problem(n, -1.0, 2.0, 2, [](std::span<const double> x, PointValue& v) {
    double a = 0, b = 0;
    for (double xi : x) {
      a += xi * xi;
      b += (xi - 1) * (xi - 1);
    }
    v.outputs = {a, b};
  });
}

// A population and generations each algorithm accepts, small enough for a test.
Options Small(const PagmoAlgorithmInfo& a) {
  Options o{{"population", std::int64_t{std::max(8, a.min_population)}}};
  if (a.budget != PagmoAlgorithmInfo::Budget::kAnnealing) o["generations"] = std::int64_t{5};
  for (const PagmoOptionInfo& opt : a.options) {  // their own stopping tests off: all generations run
    if (opt.name == "ftol" || opt.name == "xtol") o[std::string(opt.name)] = 0.0;
  }
  if (a.name == "moead") o["neighbours"] = std::int64_t{4};
  if (a.name == "gaco") o["ker"] = std::int64_t{8};
  if (a.name == "simulated_annealing") {
    o["n_T_adj"] = std::int64_t{2};
    o["bin_size"] = std::int64_t{3};
  }
  return o;
}

TEST(Pagmo, EveryAlgorithmMakesTheEvaluationsItPlans) {
  ASSERT_EQ(PagmoAlgorithms().size(), 12u);
  for (const PagmoAlgorithmInfo& a : PagmoAlgorithms()) {
    const Problem p = a.multi_objective ? Schaffer(3) : Sphere(3);
    const Options o = Small(a);
    ASSERT_EQ(CheckPagmoOptions(a, o), "") << a.name;
    const SolveResult r = SolveWith("pagmo:" + std::string(a.name), p, o);
    const long long planned = PagmoPlannedEvaluations(a, o, 3);
    EXPECT_EQ(r.termination, Termination::kMaxIterations) << a.name << ": " << r.BriefReport();
    EXPECT_EQ(r.num_evaluations, planned) << a.name;
    ASSERT_TRUE(r.has_best()) << a.name;
    // Each record is the design's own value, inside the bounds.
    for (const Evaluation& e : r.history) {
      for (double xi : e.x) {
        ASSERT_GE(xi, p.lower()[0]) << a.name;
        ASSERT_LE(xi, p.upper()[0]) << a.name;
      }
    }
  }
}

// The record depends on the seed alone: batches keep their order over any thread count.
TEST(Pagmo, TheSameSeedGivesTheSameRecordOnAnyThreadCount) {
  const Problem p = Schaffer(4);
  for (const std::string backend : {"pagmo:nsga2", "pagmo:cmaes", "pagmo:gaco"}) {
    const PagmoAlgorithmInfo& a = *FindPagmoAlgorithm(backend.substr(6));
    const Problem& q = a.multi_objective ? p : Sphere(4);
    const auto record = [&](int threads, std::uint64_t seed) {
      const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      std::vector<std::vector<double>> xs;
      for (const Evaluation& e : SolveWith(backend, q, Small(a), seed).history) xs.push_back(e.x);
      return xs;
    };
    const auto one = record(1, 11);
    EXPECT_EQ(one, record(2, 11)) << backend;
    EXPECT_NE(one, record(2, 12)) << backend;
  }
}

// max x + y on the unit disc (box [-2, 2]^2): sqrt(2) at (1, 1) / sqrt(2). gaco and ihs
// see the constraint natively, the others feasibility first. Stochastic: fixed seed, and a
// tolerance of 1e-2 after 6,000 evaluations.
TEST(Pagmo, ConstrainedProblemsReachTheirKnownOptimum) {
  const Problem disc(2, -2.0, 2.0, 1,
                     [](std::span<const double> x, PointValue& v) {
                       v.outputs = {-(x[0] + x[1])};
                       v.constraints = {x[0] * x[0] + x[1] * x[1]};
                     },
                     Eigen::VectorXd::Constant(1, -std::numeric_limits<double>::infinity()), Eigen::VectorXd::Ones(1));
  for (const std::string backend : {"pagmo:gaco", "pagmo:ihs", "pagmo:de1220", "pagmo:cmaes", "pagmo:sade", "pagmo:pso"}) {
    Options o{{"population", std::int64_t{30}}, {"generations", std::int64_t{200}}};
    if (backend == "pagmo:ihs") o["generations"] = std::int64_t{6000};
    if (backend == "pagmo:gaco") o["ker"] = std::int64_t{30};
    const SolveResult r = SolveWith(backend, disc, o);
    ASSERT_TRUE(r.has_best()) << backend;
    EXPECT_TRUE(r.best().feasible) << backend << ": " << r.BriefReport();
    EXPECT_NEAR(-r.best().value.objective, std::numbers::sqrt2, 1e-2) << backend << ": " << r.BriefReport();
  }
}

// The infeasible value keeps the order of violations and lies above every objective.
TEST(Pagmo, InfeasibleDesignsRankByTheirViolation) {
  EXPECT_GT(InfeasibleFitness(0.0), 1e99);
  EXPECT_LT(InfeasibleFitness(1e-9), InfeasibleFitness(1e-6));
  EXPECT_LT(InfeasibleFitness(1.0), InfeasibleFitness(1e6));
  EXPECT_LT(InfeasibleFitness(1e6), InfeasibleFitness(std::numeric_limits<double>::infinity()));
}

// ZDT1-ZDT3 (pagmo's problems, 10 variables, 30,100 evaluations): every point of the front
// rehabopt reports (the non-dominated evaluations) lies above the true front's curve h(f1)
// (at the true front g = 1 and f2 = h(f1); f2 - h(f1) measures g - 1) by at most 0.02 for
// NSGA-II and 0.05 for MOEA/D, and the front spans f1 from below 0.05 to above 0.8. MOEA/D's
// Tchebycheff sub-problems do not resolve ZDT3's disconnected front in this budget (0.69
// measured): it is checked on ZDT1 and ZDT2.
TEST(Pagmo, FrontsLieOnTheZdtFronts) {
  for (const unsigned id : {1u, 2u, 3u}) {
    const pagmo::zdt zdt(id, 10);
    const Problem p(10, 0.0, 1.0, 2, [&](std::span<const double> x, PointValue& v) {
      v.outputs = zdt.fitness(pagmo::vector_double(x.begin(), x.end()));
    });
    const auto h = [id](double f1) {
      return id == 1 ? 1 - std::sqrt(f1) : id == 2 ? 1 - f1 * f1 : 1 - std::sqrt(f1) - f1 * std::sin(10 * std::numbers::pi * f1);
    };
    for (const std::string backend : {"pagmo:nsga2", "pagmo:moead"}) {
      if (backend == "pagmo:moead" && id == 3) continue;
      const double tolerance = backend == "pagmo:nsga2" ? 0.02 : 0.05;
      const SolveResult r =
          SolveWith(backend, p, {{"population", std::int64_t{100}}, {"generations", std::int64_t{300}}});
      std::vector<std::vector<double>> f;
      for (const Evaluation& e : r.history) f.push_back(e.value.outputs);
      const std::vector<int> front = NonDominated(f, std::vector<bool>(f.size(), true));
      double lo = 1, hi = 0, worst = 0;
      for (int k : front) {
        const double gap = f[k][1] - h(f[k][0]);
        EXPECT_GE(gap, -1e-12) << "ZDT" << id << " " << backend;
        worst = std::max(worst, gap);
        lo = std::min(lo, f[k][0]);
        hi = std::max(hi, f[k][0]);
      }
      EXPECT_LT(worst, tolerance) << "ZDT" << id << " " << backend << ": " << front.size() << " front points";
      EXPECT_LT(lo, 0.05) << "ZDT" << id << " " << backend;
      EXPECT_GT(hi, 0.8) << "ZDT" << id << " " << backend;
    }
  }
}

// A closed-form front: (|x|^2, |x - 1|^2) over [-1, 2]^3 is minimised together on the
// segment x = t (1, 1, 1), t in [0, 1]: the front is (3 t^2, 3 (1 - t)^2). After 12,060
// evaluations every NSGA-II front point is within 0.03 of it (Euclidean, in objective space,
// where the front spans 3 x 3: 1 %; 0.023 measured, at the ends), spanning t in [0.05, 0.95].
TEST(Pagmo, TheFrontOfAClosedFormProblemIsFound) {
  const SolveResult r = SolveWith("pagmo:nsga2", Schaffer(3), {{"population", std::int64_t{60}}, {"generations", std::int64_t{200}}});
  std::vector<std::vector<double>> f;
  for (const Evaluation& e : r.history) f.push_back(e.value.outputs);
  const std::vector<int> front = NonDominated(f, std::vector<bool>(f.size(), true));
  double lo = 1, hi = 0;
  double worst = 0;
  for (int k : front) {
    double distance = kInf;
    for (int i = 0; i <= 30000; ++i) {
      const double t = i / 30000.0;
      distance = std::min(distance, std::hypot(f[k][0] - 3 * t * t, f[k][1] - 3 * (1 - t) * (1 - t)));
    }
    worst = std::max(worst, distance);
    const double t = std::sqrt(f[k][0] / 3);
    lo = std::min(lo, t), hi = std::max(hi, t);
  }
  EXPECT_LT(worst, 0.03) << front.size() << " front points";
  EXPECT_LT(lo, 0.05);
  EXPECT_GT(hi, 0.95);
}

// The hypervolume: a staircase with its area by hand, and ZDT1's front from NSGA-II against
// the true front's 2/3 (up to (1, 1): the integral of sqrt(f1)) within 1 %.
TEST(Pagmo, HypervolumesAgreeWithClosedForms) {
  EXPECT_DOUBLE_EQ(*Hypervolume({{1, 3}, {2, 2}, {3, 1}}, {4, 4}), 3 + 2 + 1);
  EXPECT_DOUBLE_EQ(*Hypervolume({{1, 3}, {2, 2}, {3, 1}, {5, 0}}, {4, 4}), 6);  // beyond the reference: nothing
  EXPECT_DOUBLE_EQ(*Hypervolume({}, {4, 4}), 0);
  EXPECT_FALSE(Hypervolume({{-kInf, 3}, {2, 2}}, {4, 4}));  // unbounded: none, not an exception
  EXPECT_FALSE(Hypervolume({{1, 3}}, {kInf, 4}));
  const pagmo::zdt zdt(1, 10);
  const Problem p(10, 0.0, 1.0, 2, [&](std::span<const double> x, PointValue& v) {
    v.outputs = zdt.fitness(pagmo::vector_double(x.begin(), x.end()));
  });
  const SolveResult r = SolveWith("pagmo:nsga2", p, {{"population", std::int64_t{100}}, {"generations", std::int64_t{300}}});
  std::vector<std::vector<double>> f;
  for (const Evaluation& e : r.history) f.push_back(e.value.outputs);
  std::vector<std::vector<double>> front;
  for (int k : NonDominated(f, std::vector<bool>(f.size(), true))) front.push_back(f[k]);
  const double hv = *Hypervolume(front, {1, 1});
  EXPECT_LT(hv, 2.0 / 3);
  EXPECT_GT(hv, 0.99 * 2.0 / 3);
}

TEST(Pagmo, OptionsAreCheckedAtTheirTrueWidthAndRange) {
  const PagmoAlgorithmInfo& nsga2 = *FindPagmoAlgorithm("nsga2");
  const auto why = [](const PagmoAlgorithmInfo& a, Options o) { return CheckPagmoOptions(a, o); };
  EXPECT_NE(why(nsga2, {{"population", std::int64_t{10}}}).find("a multiple of 4"), std::string::npos);
  EXPECT_NE(why(nsga2, {{"generations", (std::int64_t{1} << 32) + 1}}).find("generations must be from 1 to 1000000"),
            std::string::npos);
  EXPECT_NE(why(nsga2, {{"cr", 1.5}}).find("cr must be from"), std::string::npos);
  EXPECT_NE(why(nsga2, {{"cr", std::string("high")}}).find("cr must be a number"), std::string::npos);
  EXPECT_NE(why(nsga2, {{"sigma0", 0.3}}).find("takes no option 'sigma0'"), std::string::npos);
  const PagmoAlgorithmInfo& sa = *FindPagmoAlgorithm("simulated_annealing");
  EXPECT_NE(why(sa, {{"generations", std::int64_t{3}}}).find("takes no option 'generations'"), std::string::npos);
  EXPECT_NE(why(sa, {{"Ts", 1.0}, {"Tf", 2.0}}).find("pagmo:simulated_annealing:"), std::string::npos);  // pagmo's own
  const PagmoAlgorithmInfo& moead = *FindPagmoAlgorithm("moead");
  EXPECT_NE(why(moead, {{"population", std::int64_t{20}}}).find("neighbours = 20 must be less than the population"),
            std::string::npos);
  EXPECT_NE(why(moead, {{"decomposition", std::string("max")}}).find("one of \"tchebycheff\""), std::string::npos);
  EXPECT_EQ(why(nsga2, {{"population", std::int64_t{100}}, {"generations", std::int64_t{50}}, {"cr", 0.9}}), "");
  // The capability check: a multi-objective method needs several objectives.
  const std::vector<std::string> single = ExplainUnsupported(BackendCapabilities("pagmo:nsga2"), ProblemShape{}, {});
  ASSERT_EQ(single.size(), 1u);
  EXPECT_NE(single[0].find("needs two or more [[objective]] tables"), std::string::npos);
  EXPECT_TRUE(ExplainUnsupported(BackendCapabilities("pagmo:nsga2"), ProblemShape{.objectives = 2}, {}).empty());
}

}  // namespace
}  // namespace rehabopt
