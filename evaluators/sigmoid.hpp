#pragma once
// The smooth outputs' factor for a margin over its width (each evaluator's `smooth`
// companion of a share: 1 far inside a limit, 1/2 on it, 0 far beyond).
#include <cmath>

namespace rehabopt {

inline double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace rehabopt
