#pragma once
// Human-machine compatibility of the whole exoskeleton (issue 13; problem "exoskeleton.arm").
#include "evaluators/registry.hpp"

namespace rehabopt::exoskeleton {

// `compatibility`: the share of target human arm postures (ISB angles drawn uniformly over
// ranges; the girdle moved by the shoulder rhythm) that the exoskeleton follows
// (ArmFollower) within its joint stops and slider strokes with the GH joint's |det J| at
// least a threshold; a smooth companion of that share, the angle to the nearest GH
// singularity over the postures within the stops and strokes, and what stops the rest.
// Common random numbers, TBB over samples, the same numbers for any thread count.
EvaluatorSpec CompatibilitySpec();

}  // namespace rehabopt::exoskeleton
