#pragma once
// [requirements]: what the robot must do — the required region and orientations, the load
// box, the motion, the obstacles, the cables' size — stated once for the whole study. Each
// key goes into every evaluator and analysis table that declares it as a requirement and
// does not set it itself (a table's own value wins), so that an objective and its analysis
// cannot study different problems by accident; the resolved study shows what each table
// uses. Internal to engine/study*.
#include "engine/study_reader.hpp"
#include "engine/study_spec.hpp"

namespace rehabopt::study_loading {

// Puts the [requirements] of `spec` into its tables; a key no table this study uses declares,
// or one that is not a requirement (`samples`: how finely, not what), is an error at its line.
void PutRequirements(Reader& r, StudySpec& spec);

}  // namespace rehabopt::study_loading
