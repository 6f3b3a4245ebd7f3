#pragma once
// pagmo2's evolutionary and swarm algorithms as back-ends ("pagmo:nsga2", "pagmo:cmaes", ...).
// Every design goes through the EvaluationContext, so a pagmo run is recorded, budgeted,
// interruptible and resumable like any other: the initial population, and each generation
// of the algorithms that evaluate a generation at once (pagmo's batch fitness evaluator:
// nsga2, nspso, gaco), are one batch (concurrent over the threads, spread over MPI ranks);
// the others ask for one design at a time. A seed gives the same populations, and so the
// same record, whatever the thread or rank count.
//
// Constraints: gaco and ihs handle them natively (pagmo's constraint vector, with the run's
// constraint_tolerance); every other algorithm sees a feasibility-first objective (Deb's
// rule as a value): a feasible design its objectives, an infeasible one a value above every
// feasible one that grows with its violation, a failed evaluation (on_evaluation_failure =
// "skip") the worst of all.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

struct PagmoOptionInfo {
  std::string_view name;
  enum class Kind { kInteger, kReal, kText } kind;
  double lowest, highest;                // kInteger, kReal: the closed range
  std::vector<std::string_view> choices;  // kText
  std::string_view description;
};

struct PagmoAlgorithmInfo {
  std::string_view name;  // pagmo's class name, e.g. "nsga2"
  std::string_view description;
  bool multi_objective;     // needs two or more objectives
  bool native_constraints;  // pagmo's constraint vector (gaco, ihs)
  int min_population;
  int population_multiple;  // nsga2: a multiple of 4
  int default_population;
  // Evaluations after the initial population: generations x population (most), or
  // generations (ihs: one harmony per generation), or the annealing schedule's
  // n_T_adj x n_range_adj x bin_size x variables (simulated_annealing, no generations).
  enum class Budget { kPerGeneration, kOnePerGeneration, kAnnealing } budget;
  std::vector<PagmoOptionInfo> options;  // the algorithm's own, beside population and generations
};
const std::vector<PagmoAlgorithmInfo>& PagmoAlgorithms();
const PagmoAlgorithmInfo* FindPagmoAlgorithm(std::string_view name);

// The options every pagmo back-end takes (population, generations).
const std::vector<PagmoOptionInfo>& PagmoCommonOptions();

// "" when the options fit the algorithm (names, types, ranges, population rules), else why not.
std::string CheckPagmoOptions(const PagmoAlgorithmInfo& info,
                              const std::map<std::string, SolverOptions::OptionValue>& options);

// How many evaluations the run makes when nothing stops it early (the initial population
// included), for a problem of `variables` design variables.
long long PagmoPlannedEvaluations(const PagmoAlgorithmInfo& info,
                                  const std::map<std::string, SolverOptions::OptionValue>& options, int variables);

// The 32-bit seeds pagmo gets from the run's seed: stream 0 the initial population's, 1 the
// algorithm's (splitmix64 of the seed and the stream).
unsigned PagmoSeed(std::uint64_t seed, int stream);

// The feasibility-first value of an infeasible design of constraint violation `violation`
// (+inf for a failed evaluation): above any feasible objective, growing with the violation.
double InfeasibleFitness(double violation);

class PagmoSolver final : public Solver {
 public:
  explicit PagmoSolver(const PagmoAlgorithmInfo& info) : info_(info) {}
  std::string name() const override { return "pagmo:" + std::string(info_.name); }
  SolverCapabilities capabilities() const override;

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  const PagmoAlgorithmInfo& info_;
};

}  // namespace rehabopt
