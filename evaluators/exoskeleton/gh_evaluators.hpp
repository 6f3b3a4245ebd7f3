#pragma once
// Evaluators of the equivalent GH joint (problem "exoskeleton.gh_joint", parameters
// [alpha, beta]). Both provide analytic gradients with respect to (alpha, beta).
#include "evaluators/registry.hpp"

namespace rehabopt::exoskeleton {

// `manipulability`: mu_max over all flexion angles (Eq. 13), and min / mean |det J| over
// the flexion interval of setting `flexion` (default 0..135 deg, the paper's
// rehabilitation range).
EvaluatorSpec ManipulabilitySpec();

// `singular_flexion_angle`: the first theta2 in setting `search` where det J = 0 (Eq. 13;
// default 90..180 deg), the signed distance `margin` of the nearest singular flexion angle
// from the required `motion_range` (default 0..135 deg; negative when a singularity lies
// inside it), and `count_in_motion_range`.
EvaluatorSpec SingularFlexionAngleSpec();

}  // namespace rehabopt::exoskeleton
