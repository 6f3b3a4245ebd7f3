#include "evaluators/evaluator.hpp"

#include <cmath>
#include <stdexcept>

namespace rehabopt {
namespace {
void CheckSize(const std::string& who, const char* what, std::size_t expected, std::size_t got) {
  if (expected != got) {
    throw std::invalid_argument(who + ": " + what + " has wrong size: expected " +
                                std::to_string(expected) + ", got " + std::to_string(got));
  }
}
}  // namespace

const char* ThreadSafetyName(ThreadSafety t) {
  switch (t) {
    case ThreadSafety::kNone: return "none";
    case ThreadSafety::kPerInstance: return "per instance";
    case ThreadSafety::kFull: return "full";
  }
  return "none";
}

Evaluator::Evaluator(std::string name, int num_parameters, std::vector<OutputSpec> outputs,
                     ThreadSafety thread_safety)
    : name_(std::move(name)),
      num_parameters_(num_parameters),
      outputs_(std::move(outputs)),
      thread_safety_(thread_safety) {}

int Evaluator::OutputIndex(std::string_view output_name) const {
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    if (outputs_[i].name == output_name) return static_cast<int>(i);
  }
  return -1;
}

EvalStatus Evaluator::CheckFinite(std::span<const double> outputs) const {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (!std::isfinite(outputs[i])) {
      return EvalStatus::Failure(name_ + "." + outputs_[i].name + " is not finite (" +
                                 std::to_string(outputs[i]) + ")");
    }
  }
  return EvalStatus::Ok();
}

EvalStatus Evaluator::Eval(std::span<const double> params, std::span<double> outputs) const {
  CheckSize(name_, "parameter vector", num_parameters_, params.size());
  CheckSize(name_, "output vector", outputs_.size(), outputs.size());
  EvalStatus status = DoEval(params, outputs);
  return status.ok() ? CheckFinite(outputs) : status;
}

EvalStatus Evaluator::EvalWithGradient(std::span<const double> params, std::span<double> outputs,
                                       Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  if (!has_gradient()) throw std::logic_error(name_ + ": evaluator has no gradient");
  CheckSize(name_, "parameter vector", num_parameters_, params.size());
  CheckSize(name_, "output vector", outputs_.size(), outputs.size());
  CheckSize(name_, "Jacobian rows", outputs_.size(), jacobian.rows());
  CheckSize(name_, "Jacobian columns", num_parameters_, jacobian.cols());
  EvalStatus status = DoEvalWithGradient(params, outputs, jacobian);
  if (!status.ok()) return status;
  status = CheckFinite(outputs);
  if (status.ok() && !jacobian.allFinite()) {
    return EvalStatus::Failure(name_ + ": gradient is not finite");
  }
  return status;
}

EvalStatus Evaluator::DoEvalWithGradient(std::span<const double>, std::span<double>,
                                         Eigen::Ref<Eigen::MatrixXd>) const {
  throw std::logic_error(name_ + ": has_gradient() is true but DoEvalWithGradient is missing");
}

}  // namespace rehabopt
