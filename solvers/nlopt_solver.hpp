#pragma once
// NLopt back-end (C++ API). Constraints lb <= g <= ub become g - ub <= 0, lb - g <= 0 or
// g - lb = 0. Exceptions from the problem never cross NLopt's C callbacks: the callback
// captures them, forces a stop, and the run ends with the evaluator's own message.
#include <cstdint>
#include <string_view>
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

struct NloptAlgorithmInfo {
  std::string_view name;  // NLopt's name without the NLOPT_ prefix, e.g. "LN_COBYLA"
  int algorithm;          // nlopt::algorithm
  SolverCapabilities capabilities;
  bool stochastic;
  std::string_view description;
  bool needs_local = false;  // AUGLAG and MLSL families: option local_algorithm
};
const std::vector<NloptAlgorithmInfo>& NloptAlgorithms();
const NloptAlgorithmInfo* FindNloptAlgorithm(std::string_view name);

// The largest population a stochastic NLopt method may be given: NLopt keeps a few vectors
// per member, so 2^31 members end the run in bad_alloc.
inline constexpr std::int64_t kMaxNloptPopulation = 100000;

// "" when the options fit the algorithm: local_algorithm (a local LN_/LD_ method, required
// by the AUGLAG and MLSL families), local_xtol_rel, local_max_evaluations, population.
std::string CheckNloptOptions(const NloptAlgorithmInfo& info,
                              const std::map<std::string, SolverOptions::OptionValue>& options);

class NloptSolver final : public Solver {
 public:
  explicit NloptSolver(const NloptAlgorithmInfo& info) : info_(info) {}
  std::string name() const override { return "nlopt:" + std::string(info_.name); }
  SolverCapabilities capabilities() const override {
    SolverCapabilities c = info_.capabilities;
    c.reentrant = !info_.stochastic;  // NLopt's random generator is one global state
    return c;
  }

 protected:
  void Validate(const OptimizationProblem& problem, const SolverOptions& options) const override;
  SolveResult DoSolve(EvaluationContext& context) const override;

 private:
  const NloptAlgorithmInfo& info_;
};

}  // namespace rehabopt
