#pragma once
// Gradients for gradient-based back-ends: the problem's own when it has them, else finite
// differences whose probes are recorded evaluations (they count against the budget).
#include "solvers/solver.hpp"

namespace rehabopt {

// Evaluates x and its derivatives (`d` is resized). Returns the record of x itself; when
// a probe fails, context.stop() is set and the derivatives are unusable.
const Evaluation& EvaluateGradient(EvaluationContext& context, std::span<const double> x, PointDerivatives& d);

}  // namespace rehabopt
