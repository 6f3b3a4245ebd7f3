#pragma once
// Where a StudyProblem finds the evaluations a run already has and keeps the ones it
// computes: the run's record (record.hpp), or on another rank of `mpirun ... run`, rank 0's
// record through messages (start_ranks.hpp). Thread-safe.
#include <Eigen/Core>

#include <span>
#include <string>

#include "solvers/problem.hpp"

namespace rehabopt {

class StudyProblem;

// A design as a key of the stores' maps: the bytes of its doubles (equal designs, equal keys).
inline std::string DesignKey(std::span<const double> x) {
  return {reinterpret_cast<const char*>(x.data()), x.size() * sizeof(double)};
}

class EvaluationStore {
 public:
  virtual ~EvaluationStore() = default;
  // The value of x, if the run has it (see EvaluationRecord::Find).
  virtual bool Find(std::span<const double> x, PointValue& value) const = 0;
  // Whether Find(x) would serve x, without serving it.
  virtual bool Has(std::span<const double> x) const = 0;
  // The same for an evaluation with the outputs' Jacobian (num_outputs x design variables).
  virtual bool FindWithJacobian(std::span<const double> x, PointValue& value, Eigen::MatrixXd& jacobian) const = 0;
  // Keeps one computed evaluation, with its Jacobian when it has one.
  virtual void Store(const StudyProblem& problem, std::span<const double> x, const PointValue& value,
                     double wall_seconds, const Eigen::MatrixXd* jacobian = nullptr) = 0;
};

}  // namespace rehabopt
