#pragma once
// The last point a back-end asked about. Back-ends with separate objective, gradient and
// constraint callbacks (NLopt, Ipopt) call At() from each; one point costs one evaluation.
// Exceptions are captured here, never thrown into the back-end's own code.
#include <exception>
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

class PointCache {
 public:
  explicit PointCache(EvaluationContext& context) : context_(context) {}

  // Makes x current, with its gradient when asked. False when x could not be evaluated:
  // the evaluation failed, threw (see error()), or the run must stop (context.stop()).
  bool At(const double* x, int n, bool need_gradient);

  double objective() const { return objective_; }
  const std::vector<double>& constraints() const { return constraints_; }
  const std::vector<double>& residuals() const { return residuals_; }
  const Eigen::VectorXd& gradient() const { return derivatives_.objective; }
  const Eigen::MatrixXd& jacobian() const { return derivatives_.constraints; }
  const Eigen::MatrixXd& residual_jacobian() const { return derivatives_.residuals; }
  std::exception_ptr error() const { return error_; }
  // An evaluator exception or a stop condition: the back-end must end the run.
  bool must_stop() const { return error_ || context_.stop().has_value() || stuck(); }
  // The back-end asked for the point it just had kMaxRepeats times in a row: it makes no
  // progress, and since such requests cost no evaluation, no budget would ever end it.
  static constexpr long long kMaxRepeats = 100000;
  bool stuck() const { return repeats_ >= kMaxRepeats; }

 private:
  EvaluationContext& context_;
  std::vector<double> x_;
  bool valid_ = false;
  bool has_gradient_ = false;
  double objective_ = 0.0;
  std::vector<double> constraints_;
  std::vector<double> residuals_;
  PointDerivatives derivatives_;
  std::exception_ptr error_;
  long long repeats_ = 0;  // requests for x_ since it was evaluated
};

}  // namespace rehabopt
