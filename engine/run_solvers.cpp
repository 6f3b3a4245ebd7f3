#include "engine/run_solvers.hpp"

#include "solvers/registry.hpp"

namespace rehabopt {

std::unique_ptr<PointSet> MakePoints(const Study& study, const StudyProblem& problem, const SolverRun& run) {
  switch (*run.sampler) {
    case Sampler::kGrid: {
      std::vector<std::vector<double>> axes;
      for (const auto& d : study.design) axes.push_back(GridAxisFor(d, run));
      return GridPoints(std::move(axes));
    }
    case Sampler::kLhs: return LatinHypercube(problem.lower(), problem.upper(), run.designs, run.options.seed);
    case Sampler::kSobol: return Sobol(problem.lower(), problem.upper(), run.designs, run.options.seed, run.scramble);
    case Sampler::kPoints: break;
  }
  return ListPoints(run.points);
}

std::unique_ptr<MultiStartSolver> MakeMultiStart(const Study& study, const StudyProblem& problem, const SolverRun& run,
                                                 StartRunner* starts) {
  return std::make_unique<MultiStartSolver>(MakeSolver(run.local), MakePoints(study, problem, run), run.merge_tolerance,
                                            starts);
}

std::unique_ptr<Solver> MakeRunSolver(const Study& study, const StudyProblem& problem, const SolverRun& run,
                                      StartRunner* starts) {
  if (run.multistart()) return MakeMultiStart(study, problem, run, starts);
  if (run.sampler) return std::make_unique<SamplingSolver>(run.backend, MakePoints(study, problem, run));
  return MakeSolver(run.backend);
}

}  // namespace rehabopt
