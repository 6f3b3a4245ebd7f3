#pragma once
// A multi-start's starts handed to the ranks of `mpirun ... rehabopt run`: each rank, rank 0
// included, solves one start at a time and takes the next when it is free. A rank > 0 asks
// rank 0's record for each design before it computes it (the record serves what another
// start computed, or an earlier session of a resumed run), sends each evaluation to rank 0
// as it finishes, for the record, and its start's local run (history, termination) at the
// end, so rank 0 merges the starts as one process does. An evaluation does not depend on
// where it is computed, so the record is that of a run on one process.
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "engine/evaluation_store.hpp"
#include "engine/mpi_ranks.hpp"
#include "solvers/multistart.hpp"

namespace rehabopt {

class StartsOverRanks final : public StartRunner {  // rank 0's side
 public:
  // Made on the thread that makes the MPI calls, for the study's [[solver]] run `run`;
  // the other ranks' evaluations go to `record`, with `problem`'s columns. `handed_out`
  // counts the starts solved on other ranks.
  StartsOverRanks(MpiRanks& ranks, int run, EvaluationStore& record, const StudyProblem& problem,
                  long long& handed_out);
  // Declines (false) on another thread, or with fewer starts than ranks: the ranks then
  // evaluate each design of the starts together instead (evaluation_ranks.hpp).
  bool SolveStarts(std::vector<SolveResult>& runs, const std::function<SolveResult(int)>& solve_here) override;

 private:
  MpiRanks& ranks_;
  std::int64_t run_;
  EvaluationStore& record_;
  const StudyProblem& problem_;
  long long& handed_out_;
  std::thread::id mpi_thread_;
};

// How a rank > 0 solves start `start` of the study's [[solver]] run `run`, its
// evaluations found in and kept by `store`.
using StartSolve = std::function<SolveResult(int run, int start, EvaluationStore& store)>;
// A rank > 0 solves the start that rank 0's kTagStart `message` hands it. `end`: set when
// rank 0 ends the run meanwhile.
void FollowStart(MpiRanks& ranks, const StartSolve& solve, const std::string& message, bool& end);

}  // namespace rehabopt
