#pragma once
// Gradients for gradient-based back-ends: the problem's own when it has them, else finite
// differences whose probes are recorded evaluations (they count against the budget).
#include "solvers/solver.hpp"

namespace rehabopt {

// Evaluates x, the objective gradient and the constraint Jacobian. Returns the record of
// x itself; when a probe fails, context.stop() is set and the gradient is unusable.
const Evaluation& EvaluateGradient(EvaluationContext& context, std::span<const double> x,
                                   Eigen::Ref<Eigen::VectorXd> objective_gradient,
                                   Eigen::Ref<Eigen::MatrixXd> constraint_jacobian);

}  // namespace rehabopt
