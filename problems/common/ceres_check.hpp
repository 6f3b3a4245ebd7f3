#pragma once
// The Ceres settings of the numerical checks of closed forms (the shoulder chain, the GH
// follower): silent, dense QR, tolerances at round-off, so that a converged solve lands on
// the closed form to 1e-9 or shows that it does not. Include only in a Ceres build.
#include <ceres/ceres.h>

namespace rehabopt {

inline ceres::Solver::Options TightCeresOptions() {
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = 200;
  return options;
}

}  // namespace rehabopt
