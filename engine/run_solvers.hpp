#pragma once
// A study's [[solver]] run as the back-end that solves it: the solver, with the points of a
// sampling back-end or the starts of a multi-start.
#include <memory>

#include "engine/study.hpp"
#include "engine/study_problem.hpp"
#include "solvers/multistart.hpp"

namespace rehabopt {

// The points of a sampling back-end, or the starts of a multi-start run.
std::unique_ptr<PointSet> MakePoints(const Study& study, const StudyProblem& problem, const SolverRun& run);
// `starts`: where a multi-start may solve its starts besides here (other MPI ranks).
std::unique_ptr<MultiStartSolver> MakeMultiStart(const Study& study, const StudyProblem& problem, const SolverRun& run,
                                                 StartRunner* starts = nullptr);
std::unique_ptr<Solver> MakeRunSolver(const Study& study, const StudyProblem& problem, const SolverRun& run,
                                      StartRunner* starts = nullptr);

}  // namespace rehabopt
