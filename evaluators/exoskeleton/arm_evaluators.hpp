#pragma once
// Evaluators of the whole exoskeleton (problem "exoskeleton.arm").
#include "evaluators/registry.hpp"

namespace rehabopt::exoskeleton {

// `workspace_coverage`: the share of target arm postures -- anatomical joint angles
// sampled uniformly over target ranges (default: Table 3's human limits) -- that the
// exoskeleton reaches within its mechanism ranges (Table 3) with a dimensionless whole-arm
// manipulability above a threshold; linear Jacobian rows are divided by l6 + l7. Fixed
// samples (common random numbers): a deterministic function of the design.
EvaluatorSpec WorkspaceCoverageSpec();

// `mechanism_size`: the passive sliders' total travel and the joints' total stroke, the
// sizes a designer trades against compatibility (exo_compat_pareto.toml).
EvaluatorSpec MechanismSizeSpec();

}  // namespace rehabopt::exoskeleton
