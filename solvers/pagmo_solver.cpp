#include "solvers/pagmo_solver.hpp"

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/de1220.hpp>
#include <pagmo/algorithms/gaco.hpp>
#include <pagmo/algorithms/ihs.hpp>
#include <pagmo/algorithms/moead.hpp>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/algorithms/nspso.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/algorithms/simulated_annealing.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/batch_evaluators/member_bfe.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include <cmath>
#include <exception>
#include <limits>
#include <memory>

namespace rehabopt {
namespace {
using Options = std::map<std::string, SolverOptions::OptionValue>;
using Kind = PagmoOptionInfo::Kind;
using Budget = PagmoAlgorithmInfo::Budget;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Above any objective a design can have (SI values); an infeasible design's value starts here.
constexpr double kInfeasibleBase = 1e100;

PagmoOptionInfo Whole(std::string_view name, double lowest, double highest, std::string_view what) {
  return {name, Kind::kInteger, lowest, highest, {}, what};
}
PagmoOptionInfo Real(std::string_view name, double lowest, double highest, std::string_view what) {
  return {name, Kind::kReal, lowest, highest, {}, what};
}
PagmoOptionInfo Text(std::string_view name, std::vector<std::string_view> choices, std::string_view what) {
  return {name, Kind::kText, 0, 0, std::move(choices), what};
}
constexpr double kMaxUnsigned = 4294967295.0;

const std::vector<PagmoOptionInfo>& Tolerances() {
  static const std::vector<PagmoOptionInfo> t{
      Real("ftol", 0, kInf, "stop when the population's objective values span less (default 1e-6)"),
      Real("xtol", 0, kInf, "stop when the population's designs span less (default 1e-6)")};
  return t;
}
std::vector<PagmoOptionInfo> With(std::vector<PagmoOptionInfo> own, const std::vector<PagmoOptionInfo>& more) {
  own.insert(own.end(), more.begin(), more.end());
  return own;
}

// Which value a key has, as the kind it is declared (TOML writes 1 for 1.0).
double Number(const Options& o, std::string_view key, double fallback) {
  const auto it = o.find(std::string(key));
  if (it == o.end()) return fallback;
  if (const auto* i = std::get_if<std::int64_t>(&it->second)) return static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&it->second)) return *d;
  return fallback;
}
unsigned Count(const Options& o, std::string_view key, unsigned fallback) {
  return static_cast<unsigned>(Number(o, key, fallback));  // range-checked by CheckPagmoOptions
}
std::string Word(const Options& o, std::string_view key, std::string fallback) {
  const auto it = o.find(std::string(key));
  if (it == o.end()) return fallback;
  const auto* s = std::get_if<std::string>(&it->second);
  return s ? *s : fallback;
}

int Population(const PagmoAlgorithmInfo& info, const Options& o) {
  return static_cast<int>(Number(o, "population", info.default_population));
}
unsigned Generations(const Options& o) { return Count(o, "generations", 100); }

// The algorithm with the study's options; pagmo's constructors check their own ranges
// (std::invalid_argument). `objectives`: moead's default weights depend on it.
pagmo::algorithm MakeAlgorithm(const PagmoAlgorithmInfo& info, const Options& o, unsigned seed, int objectives) {
  const unsigned gen = Generations(o);
  const std::string_view n = info.name;
  const pagmo::bfe batches{pagmo::member_bfe{}};
  if (n == "nsga2") {
    pagmo::nsga2 a(gen, Number(o, "cr", 0.95), Number(o, "eta_c", 10.0), Number(o, "m", 0.01), Number(o, "eta_m", 50.0),
                   seed);
    a.set_bfe(batches);
    return pagmo::algorithm(a);
  }
  if (n == "moead") {
    return pagmo::algorithm(pagmo::moead(
        gen, Word(o, "weight_generation", objectives == 2 ? "grid" : "low discrepancy"),
        Word(o, "decomposition", "tchebycheff"), Count(o, "neighbours", 20), Number(o, "CR", 1.0), Number(o, "F", 0.5),
        Number(o, "eta_m", 20.0), Number(o, "realb", 0.9), Count(o, "limit", 2), true, seed));
  }
  if (n == "nspso") {
    pagmo::nspso a(gen, Number(o, "omega", 0.6), Number(o, "c1", 2.0), Number(o, "c2", 2.0), Number(o, "chi", 1.0),
                   Number(o, "v_coeff", 0.5), Count(o, "leader_selection_range", 60),
                   Word(o, "diversity_mechanism", "crowding distance"), false, seed);
    a.set_bfe(batches);
    return pagmo::algorithm(a);
  }
  // The evolution strategies keep their samples inside the bounds (force_bounds): the
  // problem is not defined outside them.
  if (n == "cmaes") {
    return pagmo::algorithm(pagmo::cmaes(gen, -1, -1, -1, -1, Number(o, "sigma0", 0.5), Number(o, "ftol", 1e-6),
                                         Number(o, "xtol", 1e-6), false, true, seed));
  }
  if (n == "xnes") {
    return pagmo::algorithm(
        pagmo::xnes(gen, -1, -1, -1, -1, Number(o, "ftol", 1e-6), Number(o, "xtol", 1e-6), false, true, seed));
  }
  if (n == "sade") {
    return pagmo::algorithm(pagmo::sade(gen, Count(o, "variant", 2), Count(o, "variant_adptv", 1),
                                        Number(o, "ftol", 1e-6), Number(o, "xtol", 1e-6), false, seed));
  }
  if (n == "de1220") {
    return pagmo::algorithm(pagmo::de1220(gen, pagmo::de1220_statics<void>::allowed_variants,
                                          Count(o, "variant_adptv", 1), Number(o, "ftol", 1e-6),
                                          Number(o, "xtol", 1e-6), false, seed));
  }
  if (n == "pso") {
    return pagmo::algorithm(pagmo::pso(gen, Number(o, "omega", 0.7298), Number(o, "eta1", 2.05), Number(o, "eta2", 2.05),
                                       Number(o, "max_vel", 0.5), Count(o, "variant", 5), Count(o, "neighb_type", 2),
                                       Count(o, "neighb_param", 4), false, seed));
  }
  if (n == "sga") {
    return pagmo::algorithm(pagmo::sga(gen, Number(o, "cr", 0.9), Number(o, "eta_c", 1.0), Number(o, "m", 0.02),
                                       Number(o, "param_m", 1.0), Count(o, "param_s", 2),
                                       Word(o, "crossover", "exponential"), Word(o, "mutation", "polynomial"),
                                       Word(o, "selection", "tournament"), seed));
  }
  if (n == "gaco") {
    pagmo::gaco a(gen, Count(o, "ker", static_cast<unsigned>(std::min(63, Population(info, o)))), Number(o, "q", 1.0),
                  Number(o, "oracle", 0.0), Number(o, "acc", 0.01), Count(o, "threshold", 1), Count(o, "n_gen_mark", 7),
                  Count(o, "impstop", 100000), Count(o, "evalstop", 100000), Number(o, "focus", 0.0), false, seed);
    a.set_bfe(batches);
    return pagmo::algorithm(a);
  }
  if (n == "ihs") {
    return pagmo::algorithm(pagmo::ihs(gen, Number(o, "phmcr", 0.85), Number(o, "ppar_min", 0.35),
                                       Number(o, "ppar_max", 0.99), Number(o, "bw_min", 1e-5), Number(o, "bw_max", 1.0),
                                       seed));
  }
  return pagmo::algorithm(pagmo::simulated_annealing(Number(o, "Ts", 10.0), Number(o, "Tf", 0.1), Count(o, "n_T_adj", 10),
                                                     Count(o, "n_range_adj", 1), Count(o, "bin_size", 20),
                                                     Number(o, "start_range", 1.0), seed));
}

// Thrown through pagmo when the run must end (budget, interrupt, a failed evaluation under
// "abort", an evaluator's exception kept in State::error).
struct StopRun {};

// What the problem's copies share (pagmo copies its problem).
struct State {
  EvaluationContext* context = nullptr;
  bool native = false;  // pagmo's own constraint vector
  int objectives = 1;
  ConstraintComponents constraints;  // native: pagmo's constraint vector
  std::exception_ptr error;
};

// The problem pagmo sees: every design evaluated by the context.
class ContextProblem {
 public:
  ContextProblem() = default;
  explicit ContextProblem(State* state) : s_(state) {}

  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    if (s_->context->stop()) throw StopRun{};
    const Evaluation* e = nullptr;
    try {
      e = &s_->context->Evaluate(x);
    } catch (...) {
      s_->error = std::current_exception();
      throw StopRun{};
    }
    pagmo::vector_double f;
    Append(*e, f);
    return f;
  }

  pagmo::vector_double batch_fitness(const pagmo::vector_double& dvs) const {
    if (s_->context->stop()) throw StopRun{};
    EvaluationContext& c = *s_->context;
    const std::size_t n = static_cast<std::size_t>(c.problem().num_variables());
    const std::size_t asked = dvs.size() / n;
    const std::size_t given = std::min<std::size_t>(asked, static_cast<std::size_t>(c.remaining_evaluations()));
    std::vector<Eigen::VectorXd> xs(given);
    for (std::size_t i = 0; i < given; ++i) xs[i] = Eigen::Map<const Eigen::VectorXd>(dvs.data() + i * n, n);
    const int before = c.num_evaluations();
    try {
      c.EvaluateBatch(xs);
    } catch (...) {
      s_->error = std::current_exception();
      throw StopRun{};
    }
    // Designs the budget, an interrupt or a failure under "abort" left out end the run.
    if (static_cast<std::size_t>(c.num_evaluations() - before) < asked) throw StopRun{};
    pagmo::vector_double f;
    for (int i = before; i < c.num_evaluations(); ++i) Append(c.evaluation(i), f);
    return f;
  }
  bool has_batch_fitness() const { return true; }

  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    const Eigen::VectorXd lo = s_->context->problem().lower(), hi = s_->context->problem().upper();
    return {{lo.data(), lo.data() + lo.size()}, {hi.data(), hi.data() + hi.size()}};
  }
  pagmo::vector_double::size_type get_nobj() const { return static_cast<std::size_t>(s_->objectives); }
  pagmo::vector_double::size_type get_nec() const { return s_->constraints.equalities.size(); }
  pagmo::vector_double::size_type get_nic() const { return s_->constraints.inequalities.size(); }
  std::string get_name() const { return "rehabopt study"; }
  pagmo::thread_safety get_thread_safety() const { return pagmo::thread_safety::none; }

 private:
  // One design's fitness vector, under the run's failure policy.
  void Append(const Evaluation& e, pagmo::vector_double& f) const {
    const SolverOptions& o = s_->context->options();
    const OptimizationProblem& p = s_->context->problem();
    if (!e.value.status.ok() && o.on_failure == SolverOptions::OnFailure::kAbort) throw StopRun{};
    const bool penalty = !e.value.status.ok() && o.on_failure == SolverOptions::OnFailure::kPenalty;
    if (s_->native) {
      if (!e.value.status.ok() && !penalty) {  // skipped: worse than anything, every constraint broken
        f.insert(f.end(), 1 + s_->constraints.equalities.size() + s_->constraints.inequalities.size(), kInfeasibleBase);
        return;
      }
      f.push_back(penalty ? (p.maximize() ? -o.failure_penalty : o.failure_penalty)
                          : p.MinimisedObjectives(e.value)[0]);
      // A penalised design sits on its constraints' bounds, as with the other back-ends.
      for (const auto* list : {&s_->constraints.equalities, &s_->constraints.inequalities}) {
        for (const ConstraintComponent& c : *list) f.push_back(penalty ? 0.0 : c.sign * (e.value.constraints[c.index] - c.bound));
      }
      return;
    }
    if (penalty) {
      f.push_back(p.maximize() ? -o.failure_penalty : o.failure_penalty);  // single objective (see capabilities)
    } else if (!e.value.status.ok()) {
      f.insert(f.end(), s_->objectives, InfeasibleFitness(kInf));
    } else if (!e.feasible) {
      f.insert(f.end(), s_->objectives, InfeasibleFitness(e.violation));
    } else {
      const std::vector<double> objectives = p.MinimisedObjectives(e.value);
      f.insert(f.end(), objectives.begin(), objectives.end());
    }
  }

  State* s_ = nullptr;
};

}  // namespace

const std::vector<PagmoOptionInfo>& PagmoCommonOptions() {
  static const std::vector<PagmoOptionInfo> common{
      Whole("population", 1, 100000, "designs per generation (each algorithm has its own least size and default)"),
      Whole("generations", 1, 1000000, "generations to evolve (default 100); not simulated_annealing")};
  return common;
}

const std::vector<PagmoAlgorithmInfo>& PagmoAlgorithms() {
  static const std::vector<PagmoAlgorithmInfo> list{
      {"nsga2", "NSGA-II (Deb et al. 2002): non-dominated sorting genetic algorithm; multi-objective", true, false, 8, 4,
       24, Budget::kPerGeneration,
       {Real("cr", 0, 0.999999, "crossover probability (default 0.95)"),
        Real("eta_c", 1, 100, "distribution index of the SBX crossover (default 10)"),
        Real("m", 0, 1, "mutation probability (default 0.01)"),
        Real("eta_m", 1, 100, "distribution index of the polynomial mutation (default 50)")}},
      {"moead", "MOEA/D-DE (Li & Zhang 2009): decomposition into scalar sub-problems; multi-objective", true, false, 3,
       1, 24, Budget::kPerGeneration,
       {Text("weight_generation", {"grid", "low discrepancy", "random"},
             "how the sub-problems' weights are made (default: grid for two objectives, low discrepancy for more)"),
        Text("decomposition", {"tchebycheff", "weighted", "bi"}, "scalarisation (default tchebycheff)"),
        Whole("neighbours", 2, 100000, "neighbourhood size, less than the population (default 20)"),
        Real("CR", 0, 1, "DE crossover rate (default 1)"), Real("F", 0, 1, "DE scale factor (default 0.5)"),
        Real("eta_m", 0, 100, "distribution index of the polynomial mutation (default 20)"),
        Real("realb", 0, 1, "chance of mating within the neighbourhood (default 0.9)"),
        Whole("limit", 0, kMaxUnsigned, "most replacements per child (default 2)")}},
      {"nspso", "non-dominated sorting particle swarm (Li 2003); multi-objective", true, false, 2, 1, 24,
       Budget::kPerGeneration,
       {Real("omega", 0, 1, "particles' inertia (default 0.6)"), Real("c1", 0, 10, "memory weight (default 2)"),
        Real("c2", 0, 10, "leader weight (default 2)"), Real("chi", 0, 10, "velocity scaling (default 1)"),
        Real("v_coeff", 1e-9, 1, "velocity limit, a fraction of the box (default 0.5)"),
        Whole("leader_selection_range", 1, 100, "percentage of the front leaders are drawn from (default 60)"),
        Text("diversity_mechanism", {"crowding distance", "niche count", "max min"},
             "how leaders are chosen (default crowding distance)")}},
      {"cmaes", "CMA-ES (Hansen): covariance matrix adaptation evolution strategy", false, false, 5, 1, 20,
       Budget::kPerGeneration,
       With({Real("sigma0", 1e-9, 1, "initial step, a fraction of the box (default 0.5)")}, Tolerances())},
      {"xnes", "exponential natural evolution strategy (Glasmachers et al. 2010)", false, false, 4, 1, 20,
       Budget::kPerGeneration, Tolerances()},
      {"sade", "self-adaptive differential evolution (jDE / iDE)", false, false, 7, 1, 20, Budget::kPerGeneration,
       With({Whole("variant", 1, 18, "mutation variant (default 2, rand/1/exp)"),
             Whole("variant_adptv", 1, 2, "adaptation scheme: 1 jDE, 2 iDE (default 1)")},
            Tolerances())},
      {"de1220", "differential evolution with self-adapted variant (pagmo's DE 1220)", false, false, 7, 1, 20,
       Budget::kPerGeneration,
       With({Whole("variant_adptv", 1, 2, "adaptation scheme: 1 jDE, 2 iDE (default 1)")}, Tolerances())},
      {"pso", "particle swarm optimisation (Poli et al. 2007)", false, false, 2, 1, 20, Budget::kPerGeneration,
       {Real("omega", 0, 1, "inertia or constriction (default 0.7298)"),
        Real("eta1", 0, 4, "social component (default 2.05)"), Real("eta2", 0, 4, "cognitive component (default 2.05)"),
        Real("max_vel", 1e-9, 1, "velocity limit, a fraction of the box (default 0.5)"),
        Whole("variant", 1, 6, "update rule (default 5, constriction)"),
        Whole("neighb_type", 1, 4, "swarm topology: 1 gbest, 2 lbest, 3 von Neumann, 4 adaptive random (default 2)"),
        Whole("neighb_param", 1, 100000, "neighbourhood size, less than the population (default 4)")}},
      {"sga", "simple genetic algorithm (crossover, mutation, selection)", false, false, 2, 1, 20,
       Budget::kPerGeneration,
       {Real("cr", 0, 1, "crossover probability (default 0.9)"),
        Real("eta_c", 1, 100, "SBX distribution index (default 1)"), Real("m", 0, 1, "mutation probability (default 0.02)"),
        Real("param_m", 0, 100, "mutation width or distribution index (default 1)"),
        Whole("param_s", 1, 100000, "tournament size or truncation count, at most the population (default 2)"),
        Text("crossover", {"exponential", "binomial", "single", "sbx"}, "crossover (default exponential)"),
        Text("mutation", {"gaussian", "uniform", "polynomial"}, "mutation (default polynomial)"),
        Text("selection", {"tournament", "truncated"}, "selection (default tournament)")}},
      {"gaco", "extended ant colony optimisation (Schlueter et al.); native constraints", false, true, 2, 1, 63,
       Budget::kPerGeneration,
       {Whole("ker", 2, 100000, "solutions kept in the archive, at most the population (default min(63, population))"),
        Real("q", 0, 1e6, "convergence speed (default 1)"),
        Real("oracle", 0, 1e300, "oracle parameter of the penalty (default 0: off)"),
        Real("acc", 0, 1e300, "accuracy of the constraint penalty (default 0.01)"),
        Whole("threshold", 1, 1000000, "generation from which the focus grows, at most generations (default 1)"),
        Whole("n_gen_mark", 1, kMaxUnsigned, "how fast the standard deviations shrink (default 7)"),
        Whole("impstop", 1, kMaxUnsigned, "stop after this many generations without improvement (default 100000)"),
        Whole("evalstop", 1, kMaxUnsigned, "stop after this many evaluations without improvement (default 100000)"),
        Real("focus", 0, 1e6, "focus on the best (default 0)")}},
      {"ihs", "improved harmony search (Mahdavi et al. 2007); one design per generation; native constraints", false,
       true, 1, 1, 20, Budget::kOnePerGeneration,
       {Real("phmcr", 0, 1, "chance of taking a value from memory (default 0.85)"),
        Real("ppar_min", 1e-9, 1, "least pitch-adjustment rate (default 0.35)"),
        Real("ppar_max", 1e-9, 1, "largest pitch-adjustment rate (default 0.99)"),
        Real("bw_min", 1e-300, 1e300, "least bandwidth (default 1e-5)"),
        Real("bw_max", 1e-300, 1e300, "largest bandwidth (default 1)")}},
      {"simulated_annealing", "simulated annealing (Corana et al.) from the best of the population", false, false, 1,
       1, 10, Budget::kAnnealing,
       {Real("Ts", 1e-300, 1e300, "starting temperature (default 10)"),
        Real("Tf", 1e-300, 1e300, "final temperature, below Ts (default 0.1)"),
        Whole("n_T_adj", 1, 100000, "temperature adjustments (default 10)"),
        Whole("n_range_adj", 1, 100000, "range adjustments per temperature (default 1)"),
        Whole("bin_size", 1, 100000, "mutations per range adjustment and variable (default 20)"),
        Real("start_range", 1e-9, 1, "first neighbourhood, a fraction of the box (default 1)")}},
  };
  return list;
}

const PagmoAlgorithmInfo* FindPagmoAlgorithm(std::string_view name) {
  for (const auto& a : PagmoAlgorithms()) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

std::string CheckPagmoOptions(const PagmoAlgorithmInfo& info, const Options& options) {
  const std::string who = "pagmo:" + std::string(info.name);
  for (const auto& [key, value] : options) {
    const PagmoOptionInfo* spec = nullptr;
    for (const auto* list : {&PagmoCommonOptions(), &info.options}) {
      for (const PagmoOptionInfo& o : *list) {
        if (o.name == key) spec = &o;
      }
    }
    if (!spec || (key == "generations" && info.budget == Budget::kAnnealing)) {
      std::string known = "population";
      if (info.budget != Budget::kAnnealing) known += ", generations";
      for (const PagmoOptionInfo& o : info.options) known += ", " + std::string(o.name);
      return who + " takes no option '" + key + "' (it takes " + known + ")";
    }
    if (spec->kind == Kind::kText) {
      const auto* text = std::get_if<std::string>(&value);
      std::string choices;
      bool found = false;
      for (std::string_view c : spec->choices) {
        choices += (choices.empty() ? "\"" : ", \"") + std::string(c) + "\"";
        found = found || (text && *text == c);
      }
      if (!found) return key + " must be one of " + choices;
      continue;
    }
    const auto* whole = std::get_if<std::int64_t>(&value);
    const auto* real = std::get_if<double>(&value);
    if (spec->kind == Kind::kInteger ? !whole : !(whole || real)) {
      return key + " must be " + (spec->kind == Kind::kInteger ? "an integer" : "a number");
    }
    // Integers compared as integers: 2^32 + 1 must not pass as 1 in pagmo's unsigned.
    const bool inside = whole ? *whole >= spec->lowest && *whole <= spec->highest
                              : *real >= spec->lowest && *real <= spec->highest;
    if (!inside) {
      const auto text = [](double v) {
        return v == kInf ? std::string("inf") : v == std::floor(v) && std::abs(v) < 1e15 ? std::to_string(static_cast<long long>(v)) : std::to_string(v);
      };
      return key + " must be from " + text(spec->lowest) + " to " + text(spec->highest);
    }
  }
  const int population = Population(info, options);
  if (population < info.min_population || population % info.population_multiple != 0) {
    return who + " needs population >= " + std::to_string(info.min_population) +
           (info.population_multiple > 1 ? " and a multiple of " + std::to_string(info.population_multiple) : "") +
           ", got " + std::to_string(population);
  }
  const auto at_most_population = [&](std::string_view key, unsigned fallback) -> std::string {
    if (Count(options, key, fallback) > static_cast<unsigned>(population) ||
        (key == "neighbours" && Count(options, key, fallback) >= static_cast<unsigned>(population))) {
      return std::string(key) + " = " + std::to_string(Count(options, key, fallback)) + " must be " +
             (key == "neighbours" ? "less than" : "at most") + " the population (" + std::to_string(population) + ")";
    }
    return "";
  };
  if (info.name == "moead") {
    if (auto why = at_most_population("neighbours", 20); !why.empty()) return why;
  } else if (info.name == "pso") {
    if (auto why = at_most_population("neighb_param", 4); !why.empty()) return why;
  } else if (info.name == "sga") {
    if (auto why = at_most_population("param_s", 2); !why.empty()) return why;
  } else if (info.name == "gaco") {
    if (auto why = at_most_population("ker", static_cast<unsigned>(std::min(63, population))); !why.empty()) return why;
    if (Count(options, "threshold", 1) > Generations(options)) return "threshold must be at most generations";
  }
  try {
    MakeAlgorithm(info, options, 0, 2);  // pagmo's own checks (e.g. Tf < Ts, ppar_min <= ppar_max)
  } catch (const std::exception& e) {
    return who + ": " + e.what();
  }
  return "";
}

long long PagmoPlannedEvaluations(const PagmoAlgorithmInfo& info, const Options& options, int variables) {
  const long long population = Population(info, options);
  const long long generations = Generations(options);
  switch (info.budget) {
    case Budget::kPerGeneration: return population * (generations + 1);
    case Budget::kOnePerGeneration: return population + generations;
    case Budget::kAnnealing:
      return population + static_cast<long long>(Count(options, "n_T_adj", 10)) * Count(options, "n_range_adj", 1) *
                              Count(options, "bin_size", 20) * variables;
  }
  return population;
}

unsigned PagmoSeed(std::uint64_t seed, int stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (static_cast<std::uint64_t>(stream) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return static_cast<unsigned>(z ^ (z >> 31));
}

double InfeasibleFitness(double violation) {
  // violation / (1 + violation) keeps the order of violations from 0 to +inf within [0, 1].
  return kInfeasibleBase * (1.0 + (std::isinf(violation) ? 1.0 : violation / (1.0 + violation)));
}

SolverCapabilities PagmoSolver::capabilities() const {
  return {.inequality_constraints = true, .equality_constraints = true, .needs_finite_bounds = true,
          .needs_budget = false, .uses_gradient = false, .can_skip_failures = true, .reentrant = true,
          .least_squares_only = false, .multi_objective = info_.multi_objective};
}

void PagmoSolver::Validate(const OptimizationProblem&, const SolverOptions& options) const {
  if (const std::string why = CheckPagmoOptions(info_, options.backend_options); !why.empty()) {
    throw InvalidProblemError(name() + ": " + why);
  }
}

SolveResult PagmoSolver::DoSolve(EvaluationContext& context) const {
  const OptimizationProblem& p = context.problem();
  const SolverOptions& o = context.options();
  State state;
  state.context = &context;
  state.native = info_.native_constraints;
  state.objectives = info_.multi_objective ? p.num_objectives() : 1;
  if (state.native) state.constraints = SplitConstraints(p);
  const long long planned = PagmoPlannedEvaluations(info_, o.backend_options, p.num_variables());
  try {
    pagmo::problem problem{ContextProblem(&state)};
    if (state.native && problem.get_nc() > 0) problem.set_c_tol(o.constraint_tolerance);
    pagmo::population population(problem, pagmo::bfe(pagmo::member_bfe{}),
                                 static_cast<pagmo::population::size_type>(Population(info_, o.backend_options)),
                                 PagmoSeed(o.seed, 0));
    const pagmo::algorithm algorithm = MakeAlgorithm(info_, o.backend_options, PagmoSeed(o.seed, 1), state.objectives);
    algorithm.evolve(population);
  } catch (const StopRun&) {
    if (state.error) std::rethrow_exception(state.error);
    return context.Finish(*context.stop(), context.stop_message());
  } catch (const std::exception& e) {
    if (state.error) std::rethrow_exception(state.error);
    return context.Finish(Termination::kSolverFailure, "pagmo: " + std::string(e.what()));
  }
  if (context.num_evaluations() < planned) {
    return context.Finish(Termination::kConverged, "pagmo: the algorithm's own stopping test ended it after " +
                                                       std::to_string(context.num_evaluations()) + " of " +
                                                       std::to_string(planned) + " planned evaluations");
  }
  return context.Finish(Termination::kMaxIterations,
                        info_.budget == Budget::kAnnealing
                            ? "pagmo: annealing schedule done"
                            : "pagmo: generations = " + std::to_string(Generations(o.backend_options)) + " done");
}

}  // namespace rehabopt
