#pragma once
// One study's evaluations spread over MPI ranks (`mpirun -n N rehabopt run STUDY`). Rank 0
// runs the study as always: solvers, record, summary. A batch of points (what the sampling
// back-ends ask for: grid, LHS, Sobol, points) is cut into chunks that the ranks take as
// they become free, rank 0's own threads included. The other ranks evaluate their chunks
// on the same problem, built from the run's study.resolved.toml (its evaluation key
// checked), and send the values back. A point's value does not depend on where it was
// computed (its Monte-Carlo samples follow from the design and the seed), so the record
// is the record of a run on one rank.
#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/mpi_ranks.hpp"
#include "solvers/problem.hpp"

namespace rehabopt {

// The values of a batch of points, wherever they were computed.
struct SpreadValues {
  std::vector<PointValue> values;
  std::vector<double> seconds;  // each point's own evaluation time
  std::vector<char> done;       // 0: left undone by an interrupt
};

class EvaluationRanks {  // rank 0's side
 public:
  explicit EvaluationRanks(MpiRanks& ranks) : ranks_(ranks) {}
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

 private:
  MpiRanks& ranks_;
  long long next_batch_ = 0;  // replies of an earlier, interrupted batch are told apart
};

// What a rank > 0 evaluates: the problem of a resolved study, or an error when the file
// does not give the key rank 0 announced.
using ProblemLoader =
    std::function<std::shared_ptr<const OptimizationProblem>(const std::filesystem::path& resolved, const std::string& key)>;

// Rank > 0 of `mpirun ... rehabopt run`: evaluates what rank 0 sends until it says stop.
void ServeEvaluations(MpiRanks& ranks, const ProblemLoader& load);

}  // namespace rehabopt
