#include "solvers/nlopt_solver.hpp"

#include <cmath>
#include <exception>
#include <nlopt.hpp>

#include "solvers/point_cache.hpp"

namespace rehabopt {

const std::vector<NloptAlgorithmInfo>& NloptAlgorithms() {
  // Capabilities per NLopt's algorithm documentation.
  constexpr SolverCapabilities kBound{};
  constexpr SolverCapabilities kIneq{.inequality_constraints = true};
  constexpr SolverCapabilities kIneqEq{.inequality_constraints = true, .equality_constraints = true};
  constexpr SolverCapabilities kGlobal{.needs_finite_bounds = true, .needs_budget = true};
  constexpr SolverCapabilities kGlobalIneq{.inequality_constraints = true, .needs_finite_bounds = true,
                                           .needs_budget = true};
  constexpr SolverCapabilities kGlobalIneqEq{.inequality_constraints = true, .equality_constraints = true,
                                             .needs_finite_bounds = true, .needs_budget = true};
  auto grad = [](SolverCapabilities c) {
    c.uses_gradient = true;
    return c;
  };
  static const std::vector<NloptAlgorithmInfo> table{
      {"LN_COBYLA", nlopt::LN_COBYLA, kIneqEq, false, "local, derivative-free, linear approximations; constraints"},
      {"LN_BOBYQA", nlopt::LN_BOBYQA, kBound, false, "local, derivative-free, quadratic models; bounds only"},
      {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD, kBound, false, "local, derivative-free simplex; bounds only"},
      {"LN_SBPLX", nlopt::LN_SBPLX, kBound, false, "local, derivative-free subspace simplex; bounds only"},
      {"GN_DIRECT_L", nlopt::GN_DIRECT_L, kGlobal, false, "global, deterministic DIRECT-L; bounds only"},
      {"GN_ORIG_DIRECT_L", nlopt::GN_ORIG_DIRECT_L, kGlobalIneq, false,
       "global, original DIRECT-L; inequality constraints"},
      {"GN_ISRES", nlopt::GN_ISRES, kGlobalIneqEq, true,
       "global, stochastic ranking evolution strategy; constraints"},
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM, kGlobal, true, "global, controlled random search; bounds only"},
      {"GN_ESCH", nlopt::GN_ESCH, kGlobal, true, "global, evolutionary; bounds only"},
      {"LD_SLSQP", nlopt::LD_SLSQP, grad(kIneqEq), false, "local, gradient-based SQP; constraints"},
      {"LD_MMA", nlopt::LD_MMA, grad(kIneq), false, "local, gradient-based MMA; inequality constraints"},
      {"LD_CCSAQ", nlopt::LD_CCSAQ, grad(kIneq), false, "local, gradient-based CCSA; inequality constraints"},
      {"LD_LBFGS", nlopt::LD_LBFGS, grad(kBound), false, "local, gradient-based L-BFGS; bounds only"},
  };
  return table;
}

const NloptAlgorithmInfo* FindNloptAlgorithm(std::string_view name) {
  for (const auto& a : NloptAlgorithms()) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

namespace {

Termination FromNlopt(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return Termination::kConverged;
    case nlopt::STOPVAL_REACHED: return Termination::kStopValueReached;
    case nlopt::FTOL_REACHED: return Termination::kFtolReached;
    case nlopt::XTOL_REACHED: return Termination::kXtolReached;
    case nlopt::MAXEVAL_REACHED: return Termination::kMaxEvaluations;
    case nlopt::MAXTIME_REACHED: return Termination::kMaxTime;
    case nlopt::ROUNDOFF_LIMITED: return Termination::kRoundoffLimited;
    default: return Termination::kSolverFailure;
  }
}

// One constraint component as NLopt sees it: sign * (g[index] - bound) (<= or == 0).
struct Component {
  int index;
  double sign;
  double bound;
};

// What the callbacks share: the point cache and how constraints map to NLopt's.
struct CallbackState {
  PointCache* cache;
  double sign;  // -1 when maximising
  std::vector<Component> inequalities, equalities;
  nlopt::opt* opt;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* s = static_cast<CallbackState*>(data);
  if (!s->cache->At(x, static_cast<int>(n), grad != nullptr)) {
    s->opt->force_stop();
    return HUGE_VAL;
  }
  if (grad) {
    for (unsigned i = 0; i < n; ++i) grad[i] = s->sign * s->cache->gradient()[i];
  }
  return s->sign * s->cache->objective();
}

template <bool kEquality>
void Constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* s = static_cast<CallbackState*>(data);
  const auto& comps = kEquality ? s->equalities : s->inequalities;
  if (!s->cache->At(x, static_cast<int>(n), grad != nullptr)) {
    s->opt->force_stop();
    for (unsigned k = 0; k < m; ++k) result[k] = HUGE_VAL;
    return;
  }
  for (unsigned k = 0; k < m; ++k) {
    const Component& c = comps[k];
    result[k] = c.sign * (s->cache->constraints()[c.index] - c.bound);
    if (grad) {
      for (unsigned i = 0; i < n; ++i) grad[k * n + i] = c.sign * s->cache->jacobian()(c.index, i);
    }
  }
}

}  // namespace

SolveResult NloptSolver::DoSolve(EvaluationContext& context) const {
  const OptimizationProblem& p = context.problem();
  const SolverOptions& o = context.options();
  const unsigned n = static_cast<unsigned>(p.num_variables());
  nlopt::opt opt(static_cast<nlopt::algorithm>(info_.algorithm), n);

  const Eigen::VectorXd lb = p.lower(), ub = p.upper(), x0 = p.initial();
  opt.set_lower_bounds(std::vector<double>(lb.data(), lb.data() + n));
  opt.set_upper_bounds(std::vector<double>(ub.data(), ub.data() + n));
  if (o.xtol_rel > 0) opt.set_xtol_rel(o.xtol_rel);
  if (o.ftol_rel > 0) opt.set_ftol_rel(o.ftol_rel);
  if (o.ftol_abs > 0) opt.set_ftol_abs(o.ftol_abs);
  if (o.max_evaluations > 0) opt.set_maxeval(o.max_evaluations);
  if (o.max_time_seconds > 0) opt.set_maxtime(o.max_time_seconds);
  if (info_.stochastic) nlopt::srand(static_cast<unsigned long>(o.seed));  // NLopt's RNG is global

  PointCache cache(context);
  CallbackState state{&cache, p.maximize() ? -1.0 : 1.0, {}, {}, &opt};
  const Eigen::VectorXd cl = p.constraint_lower(), cu = p.constraint_upper();
  for (int i = 0; i < cl.size(); ++i) {
    if (cl[i] == cu[i]) {
      state.equalities.push_back({i, 1.0, cl[i]});
      continue;
    }
    if (std::isfinite(cu[i])) state.inequalities.push_back({i, 1.0, cu[i]});
    if (std::isfinite(cl[i])) state.inequalities.push_back({i, -1.0, cl[i]});
  }
  opt.set_min_objective(Objective, &state);
  if (!state.inequalities.empty()) {
    opt.add_inequality_mconstraint(Constraints<false>, &state,
                                   std::vector<double>(state.inequalities.size(), o.constraint_tolerance));
  }
  if (!state.equalities.empty()) {
    opt.add_equality_mconstraint(Constraints<true>, &state,
                                 std::vector<double>(state.equalities.size(), o.constraint_tolerance));
  }

  std::vector<double> x(x0.data(), x0.data() + n);
  double f = 0;
  nlopt::result code = nlopt::FAILURE;
  std::string failure;
  try {
    code = opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    code = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    code = nlopt::ROUNDOFF_LIMITED;
  } catch (const std::exception& e) {  // invalid_argument, bad_alloc, runtime_error ("nlopt failure")
    failure = e.what();
    if (const char* detail = opt.get_errmsg()) failure += std::string(": ") + detail;
  }
  // Our own stops first: they carry the reason NLopt does not know.
  if (cache.error()) std::rethrow_exception(cache.error());
  if (context.stop()) return context.Finish(*context.stop(), context.stop_message());
  if (code == nlopt::FORCED_STOP || !failure.empty()) {
    return context.Finish(Termination::kSolverFailure,
                          "NLopt: " + (failure.empty() ? std::string("forced stop") : failure));
  }
  return context.Finish(FromNlopt(code), "");
}

}  // namespace rehabopt
