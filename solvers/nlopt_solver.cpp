#include "solvers/nlopt_solver.hpp"

#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <type_traits>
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
      {"LN_PRAXIS", nlopt::LN_PRAXIS, kBound, false, "local, derivative-free principal axis; bounds only"},
      {"LN_NEWUOA_BOUND", nlopt::LN_NEWUOA_BOUND, kBound, false, "local, derivative-free NEWUOA; bounds only"},
      {"LD_TNEWTON_PRECOND_RESTART", nlopt::LD_TNEWTON_PRECOND_RESTART, grad(kBound), false,
       "local, gradient-based truncated Newton; bounds only"},
      {"LD_VAR2", nlopt::LD_VAR2, grad(kBound), false, "local, gradient-based shifted limited-memory variable metric; bounds only"},
      {"GN_DIRECT", nlopt::GN_DIRECT, kGlobal, false, "global, deterministic DIRECT; bounds only"},
      {"AUGLAG", nlopt::AUGLAG, kIneqEq, false,
       "augmented Lagrangian around local_algorithm; constraints", true},
      {"AUGLAG_EQ", nlopt::AUGLAG_EQ, kIneqEq, false,
       "augmented Lagrangian for equalities, local_algorithm handles inequalities", true},
      {"G_MLSL", nlopt::G_MLSL, kGlobal, true, "global multi-level single linkage around local_algorithm; bounds only", true},
      {"G_MLSL_LDS", nlopt::G_MLSL_LDS, kGlobal, true,
       "global MLSL with low-discrepancy starts around local_algorithm; bounds only", true},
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
using Options = std::map<std::string, SolverOptions::OptionValue>;

template <typename T>
std::optional<T> Get(const Options& o, const std::string& key) {
  const auto it = o.find(key);
  if (it == o.end()) return std::nullopt;
  if (const T* v = std::get_if<T>(&it->second)) return *v;
  if constexpr (std::is_same_v<T, double>) {  // TOML writes 1 for 1.0
    if (const auto* i = std::get_if<std::int64_t>(&it->second)) return static_cast<double>(*i);
  }
  return std::nullopt;
}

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

// What the callbacks share: the point cache and how constraints map to NLopt's.
struct CallbackState {
  PointCache* cache;
  double sign;  // -1 when maximising
  ConstraintComponents constraints;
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
  const auto& comps = kEquality ? s->constraints.equalities : s->constraints.inequalities;
  if (!s->cache->At(x, static_cast<int>(n), grad != nullptr)) {
    s->opt->force_stop();
    for (unsigned k = 0; k < m; ++k) result[k] = HUGE_VAL;
    return;
  }
  for (unsigned k = 0; k < m; ++k) {
    const ConstraintComponent& c = comps[k];
    result[k] = c.sign * (s->cache->constraints()[c.index] - c.bound);
    if (grad) {
      for (unsigned i = 0; i < n; ++i) grad[k * n + i] = c.sign * s->cache->jacobian()(c.index, i);
    }
  }
}

}  // namespace

std::string CheckNloptOptions(const NloptAlgorithmInfo& info, const Options& options) {
  for (const auto& [key, value] : options) {
    if (key == "local_algorithm" && info.needs_local) {
      const auto* name = std::get_if<std::string>(&value);
      const NloptAlgorithmInfo* local = name ? FindNloptAlgorithm(*name) : nullptr;
      if (!local || local->needs_local || local->capabilities.needs_budget) {
        return "local_algorithm must name a local NLopt method such as \"LN_BOBYQA\" or \"LD_LBFGS\"";
      }
    } else if (key == "local_xtol_rel" && info.needs_local) {
      const auto v = Get<double>(options, key);
      if (!v || !(*v >= 0)) return "local_xtol_rel must be a number >= 0";
    } else if ((key == "local_max_evaluations" && info.needs_local) || (key == "population" && info.stochastic)) {
      // Checked at their true width: NLopt takes them as int and unsigned, where 2^32 + 1 is 1.
      const std::int64_t most = key == "population" ? kMaxNloptPopulation : std::numeric_limits<int>::max();
      const auto v = Get<std::int64_t>(options, key);
      if (!v || *v < 0 || *v > most) return key + " must be an integer from 0 to " + std::to_string(most);
    } else {
      return "nlopt:" + std::string(info.name) + " takes no option '" + key + "'" +
             (info.needs_local ? " (it takes local_algorithm, local_xtol_rel, local_max_evaluations)"
                               : info.stochastic ? " (it takes population)" : "");
    }
  }
  if (info.needs_local && !options.count("local_algorithm")) {
    return "nlopt:" + std::string(info.name) + " needs options = { local_algorithm = \"LN_BOBYQA\" } (or another local method)";
  }
  return "";
}

void NloptSolver::Validate(const OptimizationProblem&, const SolverOptions& options) const {
  const std::string why = CheckNloptOptions(info_, options.backend_options);
  if (!why.empty()) throw InvalidProblemError(name() + ": " + why);
}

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
  // No maxeval of NLopt's own: NLopt counts its calls, and asks for the objective and each
  // constraint at one point separately, and for the point it just had; the budget counts
  // the evaluations the record has (PointCache stops NLopt when it is used up).
  if (o.max_time_seconds > 0) opt.set_maxtime(o.max_time_seconds);
  if (info_.stochastic) nlopt::srand(static_cast<unsigned long>(o.seed));  // NLopt's RNG is global
  if (const auto population = Get<std::int64_t>(o.backend_options, "population")) {
    opt.set_population(static_cast<unsigned>(*population));
  }
  if (info_.needs_local) {
    const NloptAlgorithmInfo& local_info = *FindNloptAlgorithm(*Get<std::string>(o.backend_options, "local_algorithm"));
    nlopt::opt local(static_cast<nlopt::algorithm>(local_info.algorithm), n);
    local.set_xtol_rel(Get<double>(o.backend_options, "local_xtol_rel").value_or(1e-6));
    if (const auto m = Get<std::int64_t>(o.backend_options, "local_max_evaluations")) local.set_maxeval(static_cast<int>(*m));
    opt.set_local_optimizer(local);
  }

  PointCache cache(context);
  CallbackState state{&cache, p.maximize() ? -1.0 : 1.0, SplitConstraints(p), &opt};
  opt.set_min_objective(Objective, &state);
  if (!state.constraints.inequalities.empty()) {
    opt.add_inequality_mconstraint(Constraints<false>, &state,
                                   std::vector<double>(state.constraints.inequalities.size(), o.constraint_tolerance));
  }
  if (!state.constraints.equalities.empty()) {
    opt.add_equality_mconstraint(Constraints<true>, &state,
                                 std::vector<double>(state.constraints.equalities.size(), o.constraint_tolerance));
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
  if (cache.stuck()) {
    return context.Finish(Termination::kRoundoffLimited,
                          "NLopt asked for the design it had just been given " + std::to_string(PointCache::kMaxRepeats) +
                              " times in a row (its steps no longer change the point)");
  }
  if (code == nlopt::FORCED_STOP || !failure.empty()) {
    return context.Finish(Termination::kSolverFailure,
                          "NLopt: " + (failure.empty() ? std::string("forced stop") : failure));
  }
  return context.Finish(FromNlopt(code), "");
}

}  // namespace rehabopt
