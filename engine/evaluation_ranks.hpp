#pragma once
// One study's evaluations spread over MPI ranks (`mpirun -n N rehabopt run STUDY`). Rank 0
// runs the study as always: solvers, record, summary. A batch of points (what the sampling
// back-ends ask for: grid, LHS, Sobol, points) is cut into chunks that the ranks take as
// they become free, rank 0's own threads included. The other ranks evaluate their chunks
// on the same problem, built from the run's study.resolved.toml (its evaluation key
// checked), and send the values back. A point's value does not depend on where it was
// computed (its Monte-Carlo samples follow from the design and the seed), so the record
// is the record of a run on one rank.
//
// A design evaluated on its own (what optimisers ask for, one point at a time) is
// evaluated by every rank together: each of its Monte-Carlo sums (evaluators/monte_carlo.hpp)
// is cut into one contiguous share of pieces per rank, and rank 0 puts the shares
// together in piece order, so the values are those of one rank, bit for bit.
//
// The starts of a multi-start are handed out to the ranks instead, when there are at
// least as many starts as ranks (start_ranks.hpp).
#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "engine/mpi_ranks.hpp"
#include "engine/start_ranks.hpp"
#include "solvers/problem.hpp"

namespace rehabopt {

// The values of a batch of points, wherever they were computed.
struct SpreadValues {
  std::vector<PointValue> values;
  std::vector<double> seconds;  // each point's own evaluation time
  std::vector<char> done;       // 0: left undone by an interrupt
};

// The problems the other ranks build from the resolved study, for rank 0 to evaluate
// designs of together: the study's own, and that of its [verification] (more samples).
enum class SharedProblem : int { kStudy = 0, kVerification = 1 };

class EvaluationRanks {  // rank 0's side
 public:
  explicit EvaluationRanks(MpiRanks& ranks);  // on the thread that makes the MPI calls
  ~EvaluationRanks();  // tells the other ranks that the run is over
  EvaluationRanks(const EvaluationRanks&) = delete;
  EvaluationRanks& operator=(const EvaluationRanks&) = delete;

  int size() const { return ranks_.size(); }
  // Which study the other ranks evaluate: its resolved file and evaluation key.
  void Announce(const std::filesystem::path& resolved_file, const std::string& key);
  using Compute = std::function<void(std::span<const double> x, PointValue& value)>;
  // Evaluates xs: `compute` on this rank (over its threads when `concurrent`), the other
  // ranks on theirs.
  SpreadValues Evaluate(const std::vector<Eigen::VectorXd>& xs, const Compute& compute, bool concurrent);

  // True on the thread that makes the MPI calls, when it is not inside EvaluateTogether:
  // only then may Evaluate or EvaluateTogether be called (other threads evaluate alone).
  bool Available() const;
  // One design evaluated by every rank: `evaluate` runs here with the Monte-Carlo sums
  // shared (evaluators/monte_carlo.hpp), the other ranks evaluate x on `problem` (with its
  // Jacobian when `with_jacobian`) for their shares. False when an interrupt came before
  // the other ranks' shares did: what `evaluate` gave is then incomplete and must not be kept.
  bool EvaluateTogether(SharedProblem problem, std::span<const double> x, bool with_jacobian,
                        const std::function<void()>& evaluate);

  // The starts of the multi-start run `run` (its [[solver]] index) over the ranks, the
  // other ranks' evaluations kept in `record`.
  std::unique_ptr<StartRunner> Starts(int run, EvaluationStore& record, const StudyProblem& problem) {
    return std::make_unique<StartsOverRanks>(ranks_, run, record, problem, starts_handed_out_);
  }

  // What was distributed so far: points of batches, designs evaluated together, and
  // multi-start starts solved on other ranks.
  long long points_spread() const { return points_spread_; }
  long long evaluated_together() const { return evaluated_together_; }
  long long starts_handed_out() const { return starts_handed_out_; }

 private:
  MpiRanks& ranks_;
  std::thread::id mpi_thread_;
  bool together_ = false;  // inside EvaluateTogether
  long long next_batch_ = 0;  // replies of an earlier, interrupted batch are told apart
  long long next_together_ = 0;
  long long points_spread_ = 0, evaluated_together_ = 0, starts_handed_out_ = 0;
};

// What a rank > 0 evaluates: the problems of a resolved study, indexed by SharedProblem
// (null for one the study does not have), and how it solves a multi-start's start.
struct RankStudy {
  std::vector<std::shared_ptr<const OptimizationProblem>> problems;
  StartSolve solve_start;
};
// Loads it, or throws when the file does not give the key rank 0 announced.
using ProblemLoader = std::function<RankStudy(const std::filesystem::path& resolved, const std::string& key)>;

// Rank > 0 of `mpirun ... rehabopt run`: evaluates what rank 0 sends until it says stop.
void ServeEvaluations(MpiRanks& ranks, const ProblemLoader& load);

}  // namespace rehabopt
