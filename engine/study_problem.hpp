#pragma once
// A study as the solvers see it: design variables -> problem parameters -> evaluators ->
// objective, constraints, and every metric of the record (PointValue::outputs, in the
// order of Study::metrics, SI).
#include <memory>

#include "engine/evaluation_ranks.hpp"
#include "engine/evaluation_store.hpp"
#include "engine/study.hpp"
#include "solvers/problem.hpp"

namespace rehabopt {

class StudyProblem final : public OptimizationProblem {
 public:
  // With a record, every computed evaluation is stored in it and finished ones are served
  // from it instead of being computed again. With ranks (under mpirun), the points of a
  // batch are computed over every rank (Prefetch) before they are asked for one by one,
  // and a design evaluated on its own is evaluated by all of them together, each its
  // share of the Monte-Carlo samples.
  // `shared`: which of the problems the other ranks hold this one is.
  explicit StudyProblem(const Study& study, EvaluationStore* record = nullptr, EvaluationRanks* ranks = nullptr,
                        SharedProblem shared = SharedProblem::kStudy);
  ~StudyProblem() override;

  std::vector<std::string> variable_names() const override;
  Eigen::VectorXd lower() const override;
  Eigen::VectorXd upper() const override;
  Eigen::VectorXd initial() const override;
  Eigen::VectorXd constraint_lower() const override;
  Eigen::VectorXd constraint_upper() const override;
  bool maximize() const override { return study_.maximize; }
  bool thread_safe() const override { return thread_safe_; }
  bool has_gradient() const override { return has_gradient_; }

  void Evaluate(std::span<const double> x, PointValue& value) const override;
  int num_residuals() const override { return static_cast<int>(study_.residuals.size()); }
  // A multi-objective study's objectives ([[objective]] tables), from the point's outputs.
  int num_objectives() const override;
  std::vector<double> MinimisedObjectives(const PointValue& value) const override;
  void EvaluateWithGradient(std::span<const double> x, PointValue& value, PointDerivatives& d) const override;
  void Prefetch(const std::vector<Eigen::VectorXd>& xs) const override;

  // Index of a metric in PointValue::outputs.
  int OutputIndex(const Metric& m) const { return offsets_[m.evaluator] + m.output; }

 private:
  // Runs every evaluator; fills value (and the output Jacobian w.r.t. x when asked).
  void Run(std::span<const double> x, PointValue& value, Eigen::MatrixXd* jacobian) const;
  // Run, by every rank together when it can be (EvaluationRanks::EvaluateTogether). False
  // when an interrupt left the value incomplete: it is then a failure, not to be recorded.
  bool RunHereOrTogether(std::span<const double> x, PointValue& value, Eigen::MatrixXd* jacobian) const;
  // Evaluator k as this thread uses it: the study's own instance, or for a kPerInstance
  // evaluator this thread's instance (made on first use).
  const Evaluator& EvaluatorOf(std::size_t k) const;

  struct ThreadInstances;  // the kPerInstance evaluators' instances, per thread

  const Study& study_;
  EvaluationStore* record_;
  std::vector<int> offsets_;  // first output of each evaluator in PointValue::outputs
  int num_outputs_ = 0;
  bool thread_safe_ = true;  // no evaluator is ThreadSafety::kNone
  bool has_gradient_ = true;
  bool monte_carlo_ = false;  // some evaluator sums Monte-Carlo samples
  std::unique_ptr<ThreadInstances> instances_;  // null when no evaluator is kPerInstance
  EvaluationRanks* ranks_;
  SharedProblem shared_;
  struct Prefetched;  // values computed by Prefetch, until Evaluate takes them
  std::unique_ptr<Prefetched> prefetched_;
};

}  // namespace rehabopt
