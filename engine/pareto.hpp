#pragma once
// Multi-objective studies ([[objective]] two or more times): a sweep of single-objective
// sub-problems for an optimiser back-end (weighted sums of the normalised objectives, or
// the epsilon-constraint method), and the non-dominated filter over every evaluation.
#include <memory>

#include "engine/study_problem.hpp"
#include "solvers/solver.hpp"

namespace rehabopt {

// Solves the anchors (each objective alone), then the sub-problems of [pareto] with
// `make_solver()`'s back-end; every evaluation goes into one record, in the base problem's
// terms (objective: the first objective; constraints: the study's), with
// Evaluation::start = the sub-problem's index.
SolveResult ParetoSweep(const Study& study, const StudyProblem& problem, const SolverOptions& options,
                        const std::function<std::unique_ptr<Solver>()>& make_solver, EvaluationObserver observer);

// Polishes front members: from each, an epsilon-constraint local solve with `make_solver()`'s
// back-end that minimises the first objective while keeping every other at least as good as
// the member's (normalised between the members' best and worst values). One record, in the
// base problem's terms, Evaluation::start = the member's index.
SolveResult PolishFront(const Study& study, const StudyProblem& problem, const SolverOptions& options,
                        const std::function<std::unique_ptr<Solver>()>& make_solver,
                        const std::vector<std::pair<std::vector<double>, PointValue>>& members,
                        EvaluationObserver observer);

}  // namespace rehabopt
