#pragma once
// Objectives and constraints are computed by evaluators: const, size-checked objects that
// map a problem's parameter vector (SI, ordered as in its ProblemSpec) to named outputs.
// A numerical failure is a status, never a NaN and never an exception
// (see DESIGN.md: Drake's Eval -> DoEval, Ceres' CostFunction::Evaluate).
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "problems/common/units.hpp"

namespace rehabopt {

struct EvalStatus {
  // kInterrupted: cut short by an interrupt (evaluators/interrupt.hpp), no value, never recorded.
  enum class Code { kOk, kNumericalFailure, kInterrupted };
  Code code = Code::kOk;
  std::string message;

  bool ok() const { return code == Code::kOk; }
  bool interrupted() const { return code == Code::kInterrupted; }
  static EvalStatus Ok() { return {}; }
  static EvalStatus Failure(std::string why) { return {Code::kNumericalFailure, std::move(why)}; }
  static EvalStatus Interrupted() {
    return {Code::kInterrupted, "interrupted before it finished (not recorded: a resumed run computes it)"};
  }
};

struct OutputSpec {
  std::string name;  // without unit suffix
  Quantity quantity;
  std::string description;
};

// What an evaluator allows of concurrent calls (pagmo's thread_safety, with one value more),
// declared by each evaluator and honoured by the engine:
//   kFull         Eval may run on one instance from many threads at once;
//   kPerInstance  instances are independent, but each serves one call at a time: every
//                 worker thread gets its own instance, from the evaluator's factory;
//   kNone         one call at a time in the whole process (a library with global state):
//                 the study is evaluated serially.
enum class ThreadSafety { kNone, kPerInstance, kFull };
// "none", "per instance", "full"
const char* ThreadSafetyName(ThreadSafety t);

class Evaluator {
 public:
  Evaluator(std::string name, int num_parameters, std::vector<OutputSpec> outputs, ThreadSafety thread_safety);
  virtual ~Evaluator() = default;
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  const std::string& name() const { return name_; }
  int num_parameters() const { return num_parameters_; }
  int num_outputs() const { return static_cast<int>(outputs_.size()); }
  const std::vector<OutputSpec>& outputs() const { return outputs_; }
  int OutputIndex(std::string_view output_name) const;  // -1 if unknown
  ThreadSafety thread_safety() const { return thread_safety_; }
  virtual bool has_gradient() const { return false; }

  // Checks sizes (programmer error: throws std::invalid_argument "expected N, got M"),
  // runs DoEval and turns a non-finite output into a failure status naming the output.
  EvalStatus Eval(std::span<const double> params, std::span<double> outputs) const;

  // Throws SettingError (naming the setting) for a setting that the design `params` cannot
  // carry -- a size its own dimensions cannot hold. The study loader calls it at the design's
  // initial point, so that `check` points at the setting's line; nothing by default.
  virtual void CheckDesign(std::span<const double> /*params*/) const {}

  // Outputs and their Jacobian d outputs / d params (num_outputs x num_parameters).
  // Only when has_gradient().
  EvalStatus EvalWithGradient(std::span<const double> params, std::span<double> outputs,
                              Eigen::Ref<Eigen::MatrixXd> jacobian) const;

 protected:
  virtual EvalStatus DoEval(std::span<const double> params, std::span<double> outputs) const = 0;
  virtual EvalStatus DoEvalWithGradient(std::span<const double> params, std::span<double> outputs,
                                        Eigen::Ref<Eigen::MatrixXd> jacobian) const;

 private:
  EvalStatus CheckFinite(std::span<const double> outputs) const;

  std::string name_;
  int num_parameters_;
  std::vector<OutputSpec> outputs_;
  ThreadSafety thread_safety_;
};

}  // namespace rehabopt
