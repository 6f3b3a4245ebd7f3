// A pagmo generation through the engine against pagmo evaluating the same problem itself:
// NSGA-II, 24 designs a generation, 40 generations (984 designs a run), on 2 threads. Through
// the engine each batch goes to the EvaluationContext (history, feasibility, the budget) and
// every design into the SQLite record, as in `rehabopt run`; directly, pagmo's thread_bfe
// calls the study's own problem (StudyProblem::Evaluate, no record). The argument is the
// Monte-Carlo samples of each evaluation: 40,000 (about 1 ms, the cable robot's closure
// area), or 1,000 (50 us) where the overhead shows more. The rate counts designs computed:
// the engine serves a design NSGA-II asks for again (a child equal to its parent) from the
// record, which pagmo alone computes again.
#include <benchmark/benchmark.h>
#include <pagmo/algorithms/nsga2.hpp>
#include <pagmo/batch_evaluators/thread_bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <tbb/global_control.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "engine/record.hpp"
#include "engine/study.hpp"
#include "engine/study_problem.hpp"
#include "solvers/pagmo_solver.hpp"
#include "solvers/registry.hpp"

namespace rehabopt {
namespace {

std::string CableStudyText(int samples) {
  return R"([study]
name = "bench_pagmo"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
[[design]]
name = "b_mm"
lower = 500.0
upper = 1500.0
initial = 1000.0
[[design]]
name = "e_mm"
lower = 50.0
upper = 200.0
initial = 100.0
[[objective]]
evaluator = "workspace_area"
output = "closure_area_m2"
sense = "maximize"
region_theta_deg = [0.0, 0.0]
samples = )" + std::to_string(samples) + R"(
[[objective]]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[pareto]
polish_points = 0
[[solver]]
backend = "pagmo:nsga2"
options = { population = 24, generations = 40 }
)";
}

constexpr long long kDesignsPerRun = 24 * 41;

// The study's problem as pagmo sees it directly: objectives minimised, no record.
struct DirectProblem {
  const StudyProblem* problem = nullptr;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    PointValue v;
    problem->Evaluate(x, v);
    return problem->MinimisedObjectives(v);
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    const Eigen::VectorXd lo = problem->lower(), hi = problem->upper();
    return {{lo.data(), lo.data() + lo.size()}, {hi.data(), hi.data() + hi.size()}};
  }
  pagmo::vector_double::size_type get_nobj() const { return 2; }
  pagmo::thread_safety get_thread_safety() const { return pagmo::thread_safety::constant; }
};

void BM_PagmoGenerationDirect(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const Study study = ParseStudy(CableStudyText(static_cast<int>(state.range(0))), "bench_pagmo.toml");
  const StudyProblem problem(study);
  std::uint64_t seed = 1;
  for (auto _ : state) {
    // The seeds the engine's run gives pagmo: the same populations, the same designs.
    pagmo::problem p{DirectProblem{&problem}};
    pagmo::population pop(p, pagmo::thread_bfe{}, 24, PagmoSeed(seed, 0));
    pagmo::nsga2 algorithm(40, 0.95, 10., 0.01, 50., PagmoSeed(seed++, 1));
    algorithm.set_bfe(pagmo::bfe{pagmo::thread_bfe{}});
    benchmark::DoNotOptimize(algorithm.evolve(pop));
  }
  state.SetItemsProcessed(state.iterations() * kDesignsPerRun);
}
BENCHMARK(BM_PagmoGenerationDirect)->Arg(40000)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PagmoGenerationThroughEngine(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const std::string text = CableStudyText(static_cast<int>(state.range(0)));
  Study study = ParseStudy(text, "bench_pagmo.toml");
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rehabopt_bench_pagmo_" + std::to_string(::getpid()));
  const std::unique_ptr<Solver> solver = MakeSolver("pagmo:nsga2");
  std::uint64_t seed = 1;
  long long computed = 0;
  for (auto _ : state) {
    // A fresh record each run, made and closed outside the timing: a run's cost, not a design's.
    state.PauseTiming();
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    study.solvers[0].options.seed = seed++;
    auto record = std::make_unique<EvaluationRecord>(dir, study, text, false);
    const StudyProblem problem(study, record.get());
    record->BeginRun(0);
    state.ResumeTiming();
    const SolveResult r = solver->Solve(problem, study.solvers[0].options,
                                        [&](const Evaluation& e) { record->Append(0, "pagmo:nsga2", e, problem); });
    record->Flush();
    benchmark::DoNotOptimize(r.num_evaluations);
    state.PauseTiming();
    computed += record->computed();
    record.reset();
    state.ResumeTiming();
  }
  std::filesystem::remove_all(dir);
  state.SetItemsProcessed(computed);
}
BENCHMARK(BM_PagmoGenerationThroughEngine)->Arg(40000)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rehabopt
